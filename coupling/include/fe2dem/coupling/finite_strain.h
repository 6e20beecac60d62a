// Finite-strain quantities at the coupling boundary (Kinematics::finite_strain, coupling/material.h):
// the deformation gradient of a displacement gradient, the first Piola-Kirchhoff stress of a Cauchy
// stress and back, and dP/dF from a spatial tangent. 2D is plane strain (F_zz = 1), so J = det F of
// the in-plane block. P = J sigma F^-T: Holzapfel, Nonlinear Solid Mechanics (2000), eq. 3.8.
#pragma once

#include <fe2dem/coupling/tensor.h>

#include <Eigen/LU>

namespace fe2dem::coupling
{
  /// F = I + H.
  template <int dim>
  Matrix<dim> deformation_gradient(const Tensor2<dim> &H)
  {
    return Matrix<dim>::Identity() + to_matrix<dim>(H);
  }

  /// P = J sigma F^-T (Holzapfel 2000, eq. 3.8).
  template <int dim>
  Tensor2<dim> first_piola_from_cauchy(const Matrix<dim> &sigma, const Matrix<dim> &F)
  {
    return to_tensor2<dim>(F.determinant() * sigma * F.inverse().transpose());
  }

  /// sigma = P F^T / J, symmetrised (P F^T is symmetric for a balanced stress; the FD noise is not).
  template <int dim>
  Tensor2<dim> cauchy_from_first_piola(const Tensor2<dim> &P, const Matrix<dim> &F)
  {
    const Matrix<dim> s = to_matrix<dim>(P) * F.transpose() / F.determinant();
    return symmetric_part<dim>(s);
  }

  /// T : m, a tangent (index ((i dim + j) dim + k) dim + l) applied to a dim x dim matrix.
  template <int dim>
  Matrix<dim> contract(const Tensor4<dim> &T, const Matrix<dim> &m)
  {
    Matrix<dim> r = Matrix<dim>::Zero();
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j)
        for (int a = 0; a < dim; ++a)
          for (int b = 0; b < dim; ++b)
            r(i, j) += T[index4<dim>(i, j, a, b)] * m(a, b);
    return r;
  }

  /// A_iJkL = d P_iJ / d F_kL of a material whose Cauchy stress changes by dsigma_of(l) for a velocity
  /// gradient increment l = dF F^-1. From P = J sigma F^-T: dP = J (tr(l) sigma + d sigma - sigma l^T)
  /// F^-T (dJ = J tr l, d F^-T = -l^T F^-T; derived here).
  template <int dim, class StressChange>
  Tensor4<dim> piola_tangent(const StressChange &dsigma_of, const Matrix<dim> &sigma, const Matrix<dim> &F)
  {
    const Matrix<dim> F_inv = F.inverse();
    const double      J     = F.determinant();
    Tensor4<dim>      A{};
    for (int k = 0; k < dim; ++k)
      for (int L = 0; L < dim; ++L)
        {
          // dF = e_k e_L^T: l = e_k (row L of F^-1)
          Matrix<dim> l = Matrix<dim>::Zero();
          l.row(k)      = F_inv.row(L);
          const Matrix<dim> dP = J * (l.trace() * sigma + dsigma_of(l) - sigma * l.transpose()) * F_inv.transpose();
          for (int i = 0; i < dim; ++i)
            for (int J_ = 0; J_ < dim; ++J_)
              A[index4<dim>(i, J_, k, L)] = dP(i, J_);
        }
    return A;
  }

  /// ... whose Cauchy stress moves with the Jaumann rate sigma' = c : d + w sigma - sigma w (d, w: the
  /// symmetric and skew parts of l; Holzapfel 2000, Sec. 5.3). A cheap tangent for steering Newton (the
  /// affine tangent of a DEM RVE, or where probes failed), exact for a material whose c is that of its
  /// Jaumann rate.
  template <int dim>
  Tensor4<dim> piola_tangent_from_spatial(const Tensor4<dim> &c, const Matrix<dim> &sigma, const Matrix<dim> &F)
  {
    return piola_tangent<dim>(
      [&](const Matrix<dim> &l) {
        const Matrix<dim> w = 0.5 * (l - l.transpose());
        return Matrix<dim>(contract<dim>(c, 0.5 * (l + l.transpose())) + w * sigma - sigma * w);
      },
      sigma, F);
  }

  /// ... whose stress changes by D : l, D_abkl = d sigma_ab / d l_kl over every (not symmetrised) l: the
  /// relaxed tangent of a contact network (micro/network_tangent.h, dE = l), its geometric terms
  /// included; sigma's change is taken symmetric, as the answer's stress is.
  template <int dim>
  Tensor4<dim> piola_tangent_from_velocity_gradient(const Tensor4<dim> &D, const Matrix<dim> &sigma, const Matrix<dim> &F)
  {
    return piola_tangent<dim>(
      [&](const Matrix<dim> &l) {
        const Matrix<dim> ds = contract<dim>(D, l);
        return Matrix<dim>(0.5 * (ds + ds.transpose()));
      },
      sigma, F);
  }
} // namespace fe2dem::coupling
