// Finite-difference tangent of a material point (DESIGN.md, coupling/): stresses of copies of the
// converged state driven to the trial strain plus h in each independent symmetric strain direction
// (3 in 2D, 6 in 3D), forward or central, and the measured noise of the result.
#pragma once

#include <fe2dem/coupling/finite_strain.h>
#include <fe2dem/coupling/material.h>

#include <optional>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace fe2dem::coupling
{
  enum class FiniteDifference
  {
    forward, ///< (sigma(eps + h d) - sigma(eps)) / h: one probe per direction, error O(h)
    central  ///< (sigma(eps + h d) - sigma(eps - h d)) / 2h: two probes, error O(h^2)
  };

  /// The independent components (k <= l): xx, yy, (zz,) xy, (xz, yz).
  template <int dim>
  std::vector<std::pair<int, int>> strain_directions()
  {
    if (dim == 2)
      return {{0, 0}, {1, 1}, {0, 1}};
    return {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
  }

  /// The symmetric strain direction d with d_kl = d_lk = 1/2 (k != l) or d_kk = 1, so that
  /// C : d = C_ijkl for a minor-symmetric C.
  template <int dim>
  Tensor2<dim> strain_direction(int k, int l, double h)
  {
    Tensor2<dim> d{};
    if (k == l)
      d[index2<dim>(k, k)] = h;
    else
      d[index2<dim>(k, l)] = d[index2<dim>(l, k)] = 0.5 * h;
    return d;
  }

  /// Finite strain (Kinematics::finite_strain): every component of F, 4 in 2D, 9 in 3D.
  template <int dim>
  std::vector<std::pair<int, int>> gradient_directions()
  {
    std::vector<std::pair<int, int>> d;
    for (int k = 0; k < dim; ++k)
      for (int l = 0; l < dim; ++l)
        d.emplace_back(k, l);
    return d;
  }

  template <int dim>
  Tensor2<dim> gradient_direction(int k, int l, double h)
  {
    Tensor2<dim> d{};
    d[index2<dim>(k, l)] = h;
    return d;
  }

  /// A_ijkl = (P_plus - P_minus)_ij / step: no symmetry (P is not symmetric, nor A in its minor indices).
  template <int dim>
  void set_gradient_column(Tensor4<dim> &A, int k, int l, const Tensor2<dim> &P_plus, const Tensor2<dim> &P_minus,
                           double step)
  {
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j)
        A[index4<dim>(i, j, k, l)] = (P_plus[index2<dim>(i, j)] - P_minus[index2<dim>(i, j)]) / step;
  }

  template <int dim>
  Tensor2<dim> add(const Tensor2<dim> &a, const Tensor2<dim> &b, double factor = 1.0)
  {
    Tensor2<dim> c;
    for (int i = 0; i < dim * dim; ++i)
      c[i] = a[i] + factor * b[i];
    return c;
  }

  /// C_ijkl = C_ijlk = (sigma_plus - sigma_minus)_ij / step.
  template <int dim>
  void set_tangent_column(Tensor4<dim> &C, int k, int l, const Tensor2<dim> &sigma_plus, const Tensor2<dim> &sigma_minus,
                          double step)
  {
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j)
        {
          // symmetric part of the stress difference (the Love-Weber stress is symmetric only at equilibrium)
          const double d = 0.5 * (sigma_plus[index2<dim>(i, j)] + sigma_plus[index2<dim>(j, i)] -
                                  sigma_minus[index2<dim>(i, j)] - sigma_minus[index2<dim>(j, i)]) /
                           step;
          C[index4<dim>(i, j, k, l)] = C[index4<dim>(i, j, l, k)] = d;
        }
  }

  template <int dim>
  double norm(const Tensor4<dim> &C)
  {
    double s = 0;
    for (double c : C)
      s += c * c;
    return std::sqrt(s);
  }

  /// |C_ijkl - C_klij| / |C|: zero for a hyperelastic (or associated-plastic consistent) tangent; for
  /// an FD tangent of a DEM RVE it measures the noise plus the physical non-associativity.
  template <int dim>
  double major_asymmetry(const Tensor4<dim> &C)
  {
    double d = 0;
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j)
        for (int k = 0; k < dim; ++k)
          for (int l = 0; l < dim; ++l)
            {
              const double x = C[index4<dim>(i, j, k, l)] - C[index4<dim>(k, l, i, j)];
              d += x * x;
            }
    const double n = norm<dim>(C);
    return n > 0 ? std::sqrt(d) / n : 0.0;
  }

  template <int dim>
  double relative_difference(const Tensor4<dim> &A, const Tensor4<dim> &B)
  {
    Tensor4<dim> d;
    for (std::size_t k = 0; k < d.size(); ++k)
      d[k] = A[k] - B[k];
    const double n = 0.5 * (norm<dim>(A) + norm<dim>(B));
    return n > 0 ? norm<dim>(d) / n : 0.0;
  }

  /// Raises the eigenvalues of the symmetric part of C (in Mandel notation, where eps : C : eps is the
  /// Euclidean quadratic form) to at least `floor_ratio` times the largest one; the skew part is kept.
  /// The result is positive real (eps : C : eps > 0), so a global matrix assembled from such tangents is
  /// nonsingular. An FD tangent at the strength plateau of a DEM RVE is near singular and noisy (one
  /// eigenvalue of either sign close to zero); Newton corrections K^-1 R then blow small residuals up.
  /// Raising only increases C (Loewner order), so the iteration stays contractive where the response
  /// is stable - a quasi-Newton matrix, the converged solution is unchanged (Nocedal & Wright 2006,
  /// Sec. 3.4, modified Hessian by eigenvalue modification). Returns whether C changed.
  template <int dim>
  bool floor_tangent_eigenvalues(Tensor4<dim> &C, double floor_ratio)
  {
    if (!(floor_ratio > 0))
      return false;
    const auto directions = strain_directions<dim>();
    const int  n          = static_cast<int>(directions.size());
    auto       weight     = [](const std::pair<int, int> &d) { return d.first == d.second ? 1.0 : std::sqrt(2.0); };
    Eigen::MatrixXd M(n, n);
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        {
          const auto [i, j] = directions[a];
          const auto [k, l] = directions[b];
          M(a, b)           = weight(directions[a]) * weight(directions[b]) * C[index4<dim>(i, j, k, l)];
        }
    const Eigen::MatrixXd                          S = 0.5 * (M + M.transpose());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(S);
    Eigen::VectorXd                                lambda = eigen.eigenvalues();
    const double                                   largest = lambda.maxCoeff();
    if (!(largest > 0))
      return false; // nothing to scale a floor by: the caller decides
    const double floor = floor_ratio * largest;
    if (lambda.minCoeff() >= floor)
      return false;
    for (int a = 0; a < n; ++a)
      lambda(a) = std::max(lambda(a), floor);
    const Eigen::MatrixXd skew = 0.5 * (M - M.transpose()); // not in place: M = f(M^T) aliases in Eigen
    M = eigen.eigenvectors() * lambda.asDiagonal() * eigen.eigenvectors().transpose() + skew;
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        {
          const auto [i, j]  = directions[a];
          const auto [k, l]  = directions[b];
          const double value = M(a, b) / (weight(directions[a]) * weight(directions[b]));
          C[index4<dim>(i, j, k, l)] = C[index4<dim>(j, i, k, l)] = C[index4<dim>(i, j, l, k)] =
            C[index4<dim>(j, i, l, k)] = value;
        }
    return true;
  }
  /// The floor above for a dP/dF tangent (finite strain) at P and H = F - I: it raises the spatial
  /// material stiffness c that A holds, c : d = sym((A : d F) F^T / J - tr(d) sigma + sigma d) for a
  /// symmetric d (the inverse of piola_tangent_from_spatial, coupling/finite_strain.h), and keeps the
  /// geometric terms of A (the rotation of a pre-stressed point has a negative curvature of its own).
  template <int dim>
  bool floor_piola_tangent_eigenvalues(Tensor4<dim> &A, const Tensor2<dim> &P, const Tensor2<dim> &H, double floor_ratio)
  {
    if (!(floor_ratio > 0))
      return false;
    const Matrix<dim> F = deformation_gradient<dim>(H), sigma = to_matrix<dim>(cauchy_from_first_piola<dim>(P, F));
    const double      J = F.determinant();
    Tensor4<dim>      c{};
    for (const auto &[k, l] : strain_directions<dim>())
      {
        const Matrix<dim> d  = to_matrix<dim>(strain_direction<dim>(k, l, 1.0));
        const Matrix<dim> dP  = contract<dim>(A, d * F);
        const Matrix<dim> c_d = dP * F.transpose() / J - d.trace() * sigma + sigma * d;
        set_tangent_column<dim>(c, k, l, to_tensor2<dim>(c_d), Tensor2<dim>{}, 1.0); // symmetrised
      }
    Tensor4<dim> raised = c;
    if (!floor_tangent_eigenvalues<dim>(raised, floor_ratio))
      return false;
    Tensor4<dim> change;
    for (std::size_t n = 0; n < change.size(); ++n)
      change[n] = raised[n] - c[n];
    const Tensor4<dim> dA = piola_tangent_from_spatial<dim>(change, Matrix<dim>::Zero(), F);
    for (std::size_t n = 0; n < A.size(); ++n)
      A[n] += dA[n];
    return true;
  }

  /// What the probes of a step's tangents cost (work: the points' own measure, e.g. DEM steps) and found.
  struct ProbeStatistics
  {
    double work = 0, probes = 0;
    /// tangents with a failed probe: replaced by the other side, by smaller probes, or the affine tangent
    double one_sided = 0;
    double raised    = 0; ///< tangents whose small or negative eigenvalues were raised
    double skipped   = 0; ///< directions not probed: strain components the macro problem does not excite
    double asymmetry = 0, forward_backward = 0; ///< the largest major asymmetry and forward/backward difference
  };

  /// The tangent of `point` at its trial strain from probes to strain +- h d_kl (above); with finite
  /// strain, dP/dF from probes of H +- h e_k e_l^T in each of the dim^2 components. A probe that
  /// fails (an RVE that comes apart under the extra strain) is replaced by the one on the other side;
  /// if both fail, by probes of h/8 and h/64; if those fail too, the tangent is the point's affine
  /// one. The trial itself did not fail, so the step goes on: the tangent steers Newton only.
  template <int dim, class Point>
  Tensor4<dim> probed_tangent(const Point &point, const Tensor2<dim> &strain, const Tensor2<dim> &stress,
                              double probe_size, FiniteDifference scheme, double tangent_floor,
                              ProbeStatistics &stats, Kinematics kinematics = Kinematics::small_strain,
                              double excited_fraction = 0.0)
  {
    const bool finite = kinematics == Kinematics::finite_strain;
    // Issue 25, 3: a direction whose component of the point's strain (H = F - I with finite strain) is
    // below excited_fraction of its largest is not excited by the macro problem: its columns are the
    // affine tangent's, unprobed (0: every direction probed; a point at zero strain probes them all).
    double largest = 0.0;
    for (const double e : strain)
      largest = std::max(largest, std::abs(e));
    const auto excited = [&](int k, int l) {
      return !(excited_fraction > 0.0 && largest > 0.0) ||
             std::max(std::abs(strain[k * dim + l]), std::abs(strain[l * dim + k])) >= excited_fraction * largest;
    };
    std::optional<Tensor4<dim>> affine;
    auto       direction_of = [finite](int k, int l, double h) {
      return finite ? gradient_direction<dim>(k, l, h) : strain_direction<dim>(k, l, h);
    };
    auto set_column = [finite](Tensor4<dim> &T, int k, int l, const Tensor2<dim> &plus, const Tensor2<dim> &minus,
                               double step) {
      if (finite)
        set_gradient_column<dim>(T, k, l, plus, minus, step);
      else
        set_tangent_column<dim>(T, k, l, plus, minus, step);
    };
    Tensor4<dim> C{}, forward{}, backward{};
    bool         one_sided = false;
    auto         probe   = [&](const Tensor2<dim> &d, double sign) {
      const auto a = point.probe(add<dim>(strain, d, sign));
      stats.work += a.work;
      ++stats.probes;
      return a;
    };
    // a probe that came apart (answered stress free) is no point of the tangent's curve: as a failed one
    auto failed = [](const auto &a) { return a.status == MaterialStatus::failed || a.stress_free; };
    for (const auto &[k, l] : finite ? gradient_directions<dim>() : strain_directions<dim>())
      {
        if (!excited(k, l))
          {
            if (!affine)
              affine = point.affine_tangent();
            for (int ij = 0; ij < dim * dim; ++ij)
              for (const int kl : {k * dim + l, l * dim + k}) // (k, l) and, for a symmetric strain, (l, k)
                if (!finite || kl == k * dim + l)
                  C[ij * dim * dim + kl] = (*affine)[ij * dim * dim + kl];
            ++stats.skipped;
            continue;
          }
        int tries = 0; // probes of h, h/8, h/64
        for (double h = probe_size; ; h /= 8, ++tries)
          {
            const Tensor2<dim> d    = direction_of(k, l, h);
            const auto         plus = probe(d, 1.0);
            const bool central = scheme == FiniteDifference::central;
            if (!failed(plus) && !central)
              {
                set_column(C, k, l, plus.stress, stress, h);
                break;
              }
            const auto minus = probe(d, -1.0);
            if (failed(plus) && failed(minus))
              {
                one_sided = true;
                if (tries < 2)
                  continue;
                ++stats.one_sided;
                return point.affine_tangent();
              }
            if (failed(plus))
              set_column(C, k, l, stress, minus.stress, h), one_sided = true;
            else if (failed(minus))
              set_column(C, k, l, plus.stress, stress, h), one_sided = true;
            else
              {
                set_column(C, k, l, plus.stress, minus.stress, 2 * h);
                set_column(forward, k, l, plus.stress, stress, h);
                set_column(backward, k, l, stress, minus.stress, h);
              }
            break;
          }
      }
    if (one_sided)
      ++stats.one_sided;
    stats.asymmetry = std::max(stats.asymmetry, major_asymmetry<dim>(C));
    if (scheme == FiniteDifference::central && !one_sided)
      stats.forward_backward = std::max(stats.forward_backward, relative_difference<dim>(forward, backward));
    if (finite ? floor_piola_tangent_eigenvalues<dim>(C, stress, strain, tangent_floor)
               : floor_tangent_eigenvalues<dim>(C, tangent_floor))
      ++stats.raised;
    return C;
  }

} // namespace fe2dem::coupling
