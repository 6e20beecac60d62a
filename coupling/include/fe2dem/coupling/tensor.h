// The tensors at the coupling boundary: the one type in which strains, stresses and tangents cross
// between the macro solver, the materials and the DEM RVE (dim x dim row-major arrays), and the one
// place where they become Eigen matrices (micro/'s Mat<dim>, the analytic materials' 3 x 3). The macro
// side's deal.II SymmetricTensor conversions are in macro/src/quasistatic_solver.impl.h.
#pragma once

#include <Eigen/Core>

#include <array>

namespace fe2dem::coupling
{
  /// Second-order tensors as dim x dim row-major arrays (strains and stresses are symmetric; shear
  /// strains are tensor components, not engineering strains). Stress is tension-positive Cauchy.
  template <int dim>
  using Tensor2 = std::array<double, dim * dim>;
  /// Tangent C_ijkl = d sigma_ij / d eps_kl, index ((i*dim + j)*dim + k)*dim + l, with the minor
  /// symmetries of a derivative with respect to a symmetric strain.
  template <int dim>
  using Tensor4 = std::array<double, dim * dim * dim * dim>;

  template <int dim>
  constexpr int index2(int i, int j) { return i * dim + j; }
  template <int dim>
  constexpr int index4(int i, int j, int k, int l) { return ((i * dim + j) * dim + k) * dim + l; }

  template <int dim>
  using Matrix = Eigen::Matrix<double, dim, dim>;

  template <int dim>
  Matrix<dim> to_matrix(const Tensor2<dim> &t)
  {
    Matrix<dim> m;
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j)
        m(i, j) = t[index2<dim>(i, j)];
    return m;
  }

  /// The symmetric part of a matrix (1/2 (m + m^T)) as a Tensor2.
  template <int dim>
  Tensor2<dim> symmetric_part(const Matrix<dim> &m)
  {
    Tensor2<dim> t;
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j)
        t[index2<dim>(i, j)] = 0.5 * (m(i, j) + m(j, i));
    return t;
  }

  /// The symmetric part of a dim x dim tensor in 3 x 3, zero out of plane (2D: plane strain).
  template <int dim>
  Eigen::Matrix3d embed_in_3d(const Tensor2<dim> &e)
  {
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j)
        m(i, j) = 0.5 * (e[index2<dim>(i, j)] + e[index2<dim>(j, i)]);
    return m;
  }

  /// The in-plane (first dim x dim) block of a 3 x 3 (or any n x n) tensor and of a 3D tangent.
  template <int dim, int n>
  Tensor2<dim> in_plane(const Eigen::Matrix<double, n, n> &m)
  {
    Tensor2<dim> t;
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j)
        t[index2<dim>(i, j)] = m(i, j);
    return t;
  }
  /// A dim x dim matrix as a Tensor2.
  template <int dim>
  Tensor2<dim> to_tensor2(const Matrix<dim> &m)
  {
    return in_plane<dim>(m);
  }

  template <int dim>
  Tensor4<dim> in_plane(const Tensor4<3> &c)
  {
    Tensor4<dim> t;
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j)
        for (int k = 0; k < dim; ++k)
          for (int l = 0; l < dim; ++l)
            t[index4<dim>(i, j, k, l)] = c[index4<3>(i, j, k, l)];
    return t;
  }
} // namespace fe2dem::coupling
