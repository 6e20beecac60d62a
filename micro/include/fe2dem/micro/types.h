// Small fixed-size vector algebra shared by the 2D (disk) and 3D (sphere) engine.
#pragma once

#include <fe2dem/base/errors.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace fe2dem::micro
{
  template <int dim>
  using Vec = Eigen::Matrix<double, dim, 1>;
  template <int dim>
  using Mat = Eigen::Matrix<double, dim, dim>;

  /// Angular quantities: a scalar (about the out-of-plane axis) in 2D, a vector in 3D.
  template <int dim>
  struct RotationTraits;
  template <>
  struct RotationTraits<2>
  {
    using type = double;
    static type zero() { return 0.0; }
  };
  template <>
  struct RotationTraits<3>
  {
    using type = Eigen::Vector3d;
    static type zero() { return type::Zero(); }
  };
  template <int dim>
  using Rot = typename RotationTraits<dim>::type;

  /// omega x r (2D: omega along e_z).
  inline Vec<2> cross(double omega, const Vec<2> &r) { return {-omega * r.y(), omega * r.x()}; }
  inline Vec<3> cross(const Vec<3> &a, const Vec<3> &b) { return a.cross(b); }
  /// r x f (2D: the e_z component).
  inline double cross(const Vec<2> &r, const Vec<2> &f) { return r.x() * f.y() - r.y() * f.x(); }

  /// Component k of an angular quantity (2D: the scalar itself).
  inline double &rot_component(double &a, int) { return a; }
  inline double  rot_component(const double &a, int) { return a; }
  inline double &rot_component(Eigen::Vector3d &a, int k) { return a[k]; }
  inline double  rot_component(const Eigen::Vector3d &a, int k) { return a[k]; }

  inline double squared_norm(double a) { return a * a; }
  /// in components: Eigen's SSE code on a 3-vector keeps the contact law's loop out of SIMD lanes
  inline double squared_norm(const Vec<3> &a) { return a[0] * a[0] + a[1] * a[1] + a[2] * a[2]; }
  inline double dot_rot(double a, double b) { return a * b; }
  inline double dot_rot(const Vec<3> &a, const Vec<3> &b) { return a.dot(b); }

  /// Spin (axial vector of the skew part W = (L - L^T)/2) of a velocity gradient.
  inline double spin(const Mat<2> &L) { return 0.5 * (L(1, 0) - L(0, 1)); }
  inline Vec<3> spin(const Mat<3> &L)
  {
    return {0.5 * (L(2, 1) - L(1, 2)), 0.5 * (L(0, 2) - L(2, 0)), 0.5 * (L(1, 0) - L(0, 1))};
  }

  /// The Cayley (midpoint) rotation of the spin w over a time t: (I - A/2)^-1 (I + A/2), A = [w t]x, i.e.
  /// I + 2/(1 + c.c) ([c]x + [c]x^2) with c = w t / 2 (Hughes & Winget, IJNME 15 (1980) 1862: the incrementally objective update). For the
  /// skew part of L = (H' - H) H_mid^-1 / dt of a rigid rotation H' = Q H, it is Q exactly.
  inline Mat<2> cayley_rotation(double w, double t)
  {
    const double c = 0.5 * w * t, k = 1.0 / (1.0 + c * c);
    Mat<2>       R;
    R << k * (1.0 - c * c), -2.0 * k * c, 2.0 * k * c, k * (1.0 - c * c);
    return R;
  }
  inline Mat<3> cayley_rotation(const Vec<3> &w, double t)
  {
    const Vec<3> c = 0.5 * t * w;
    Mat<3>       C;
    C << 0, -c[2], c[1], c[2], 0, -c[0], -c[1], c[0], 0;
    return Mat<3>::Identity() + (2.0 / (1.0 + c.squaredNorm())) * (C + C * C);
  }

  /// Deviatoric invariant q = sqrt(3/2 s:s) in 3D, sqrt(2 s:s) in 2D (s the deviator of the symmetric
  /// part): sigma_1 - sigma_3 for triaxial (3D) and biaxial (2D) states.
  template <int dim>
  double deviatoric_q(const Mat<dim> &stress)
  {
    const Mat<dim> sym = 0.5 * (stress + stress.transpose());
    const Mat<dim> dev = sym - sym.trace() / dim * Mat<dim>::Identity();
    return std::sqrt((dim == 3 ? 1.5 : 2.0) * dev.cwiseProduct(dev).sum());
  }

  // the errors every layer shares (base/errors.h), by their short names in micro/
  using base::InputError;
  using base::require;
  using base::round_trip_string;
  using base::SimulationError;
} // namespace fe2dem::micro
