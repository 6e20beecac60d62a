#include <fe2dem/coupling/analytic_materials.h>
#include <fe2dem/micro/types.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cstring>
#include <array>

#include <cmath>
#include <sstream>

namespace fe2dem::coupling
{
  using base::InputError;
  using base::require;

  namespace
  {
    /// Voigt index of the tensor pair (i, j) in the order of n_voigt.
    template <int dim>
    int voigt_index(int i, int j)
    {
      if (i == j)
        return i;
      if (dim == 2)
        return 2;
      const int k = 3 - i - j; // the axis not in (i, j): yz -> 3, xz -> 4, xy -> 5
      return 3 + k;
    }

    double kronecker(int i, int j) { return i == j ? 1.0 : 0.0; }
  } // namespace

  template <int dim>
  Eigen::MatrixXd isotropic_voigt_stiffness(double E, double nu)
  {
    require(E > 0, "Young's modulus", E, "> 0");
    require(nu > -1 && nu < 0.5, "Poisson's ratio", nu, "in (-1, 0.5)");
    // Lame constants: lambda = E nu / ((1 + nu)(1 - 2 nu)), mu = E / (2 (1 + nu)).
    const double lambda = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu));
    Eigen::MatrixXd c = Eigen::MatrixXd::Zero(n_voigt<dim>, n_voigt<dim>);
    for (int i = 0; i < dim; ++i)
      {
        for (int j = 0; j < dim; ++j)
          c(i, j) = lambda;
        c(i, i) += 2 * mu;
      }
    for (int a = dim; a < n_voigt<dim>; ++a)
      c(a, a) = mu;
    return c;
  }

  template <int dim>
  Tensor4<dim> tensor_from_voigt(const Eigen::MatrixXd &v)
  {
    Tensor4<dim> c{};
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j)
        for (int k = 0; k < dim; ++k)
          for (int l = 0; l < dim; ++l)
            c[index4<dim>(i, j, k, l)] = v(voigt_index<dim>(i, j), voigt_index<dim>(k, l));
    return c;
  }

  template <int dim>
  LinearElasticMaterial<dim>::LinearElasticMaterial(const Eigen::MatrixXd &v)
  {
    const int n = n_voigt<dim>;
    if (v.rows() != n || v.cols() != n)
      {
        std::ostringstream s;
        s << "the stiffness matrix of a " << dim << "D material has " << n << " x " << n << " (Voigt) entries, got "
          << v.rows() << " x " << v.cols();
        throw InputError(s.str());
      }
    if (!v.allFinite() || (v - v.transpose()).norm() > 1e-12 * v.norm())
      throw InputError("the stiffness matrix must be symmetric (major symmetry of C_ijkl) and finite");
    if (Eigen::LLT<Eigen::MatrixXd>(v).info() != Eigen::Success)
      throw InputError("the stiffness matrix must be positive definite (a stable elastic solid)");
    stiffness_ = tensor_from_voigt<dim>(v);
  }

  template <int dim>
  void LinearElasticMaterial<dim>::evaluate(const std::vector<MaterialRequest<dim>> &requests, bool need_tangent,
                                            std::vector<MaterialResponse<dim>> &responses)
  {
    responses.resize(requests.size());
    for (std::size_t p = 0; p < requests.size(); ++p)
      {
        auto &r = responses[p];
        for (int ij = 0; ij < dim * dim; ++ij)
          {
            double s = 0;
            for (int kl = 0; kl < dim * dim; ++kl)
              s += stiffness_[ij * dim * dim + kl] * requests[p].strain[kl];
            r.stress[ij] = s;
          }
        if (need_tangent)
          r.tangent = stiffness_;
        r.status = MaterialStatus::converged;
        r.message.clear();
      }
  }

  template <int dim>
  NeoHookeanMaterial<dim>::NeoHookeanMaterial(double E, double nu)
    : linearised_(isotropic_voigt_stiffness<dim>(E, nu)) // checks E, nu
  {
    lambda_ = E * nu / ((1 + nu) * (1 - 2 * nu));
    mu_     = E / (2 * (1 + nu));
  }

  template <int dim>
  void NeoHookeanMaterial<dim>::first_piola(const Matrix<dim> &F, Tensor2<dim> &P, Tensor4<dim> *A) const
  {
    // Bonet & Wood (2008) Sec. 6.4.3: P = mu F + (lambda ln J - mu) F^-T; with d ln J / dF_kL = F^-1_Lk
    // and d F^-1_Ji / dF_kL = -F^-1_Jk F^-1_Li:
    // A_iJkL = mu d_ik d_JL + lambda F^-1_Ji F^-1_Lk - (lambda ln J - mu) F^-1_Jk F^-1_Li.
    const Matrix<dim> F_inv = F.inverse();
    const double      c     = lambda_ * std::log(F.determinant()) - mu_;
    for (int i = 0; i < dim; ++i)
      for (int J = 0; J < dim; ++J)
        P[index2<dim>(i, J)] = mu_ * F(i, J) + c * F_inv(J, i);
    if (A)
      for (int i = 0; i < dim; ++i)
        for (int J = 0; J < dim; ++J)
          for (int k = 0; k < dim; ++k)
            for (int L = 0; L < dim; ++L)
              (*A)[index4<dim>(i, J, k, L)] = mu_ * kronecker(i, k) * kronecker(J, L) +
                                              lambda_ * F_inv(J, i) * F_inv(L, k) - c * F_inv(J, k) * F_inv(L, i);
  }

  template <int dim>
  void NeoHookeanMaterial<dim>::evaluate(const std::vector<MaterialRequest<dim>> &requests, bool need_tangent,
                                         std::vector<MaterialResponse<dim>> &responses)
  {
    if (this->kinematics() == Kinematics::small_strain)
      return linearised_.evaluate(requests, need_tangent, responses);
    responses.resize(requests.size());
    for (std::size_t p = 0; p < requests.size(); ++p)
      {
        auto &r   = responses[p];
        r.status  = MaterialStatus::converged;
        r.message.clear();
        const Matrix<dim> F = Matrix<dim>::Identity() + to_matrix<dim>(requests[p].strain);
        if (!(F.determinant() > 0))
          {
            r.status  = MaterialStatus::failed;
            r.message = "neo-hookean: det F = " + std::to_string(F.determinant()) + " <= 0 (an inverted element)";
            continue;
          }
        first_piola(F, r.stress, need_tangent ? &r.tangent : nullptr);
      }
  }

  void VonMisesParameters::validate() const
  {
    require(youngs_modulus > 0, "Young's modulus", youngs_modulus, "> 0");
    require(poisson_ratio > -1 && poisson_ratio < 0.5, "Poisson's ratio", poisson_ratio, "in (-1, 0.5)");
    require(yield_stress > 0, "yield stress", yield_stress, "> 0");
    // g(dgamma) = |s_trial| - 2 mu dgamma - sqrt(2/3) K(alpha + sqrt(2/3) dgamma) falls with dgamma only
    // while 2 mu + 2 H / 3 > 0: beyond, the return map has no unique solution (a snap-back at the point)
    const double shear_modulus = youngs_modulus / (2 * (1 + poisson_ratio));
    require(hardening_modulus > -3 * shear_modulus, "hardening modulus", hardening_modulus,
            "> -3 x the shear modulus (" + std::to_string(-3 * shear_modulus) + " Pa)");
    require(residual_yield_stress >= 0 && residual_yield_stress <= yield_stress, "residual yield stress",
            residual_yield_stress, "in [0, yield stress]");
  }

  template <int dim>
  VonMisesModel<dim>::VonMisesModel(const VonMisesParameters &p)
    : parameters_(p)
  {
    p.validate();
    bulk_  = p.youngs_modulus / (3 * (1 - 2 * p.poisson_ratio));
    shear_ = p.youngs_modulus / (2 * (1 + p.poisson_ratio));
  }

  template <int dim>
  typename VonMisesModel<dim>::State VonMisesModel<dim>::update(const State &committed, const Eigen::Matrix3d &strain,
                                                                      Eigen::Matrix3d &stress, Tensor4<3> *tangent) const
  {
    // Simo & Hughes (1998) Box 3.2: elastic predictor, radial return onto f = |s| - sqrt(2/3) K(alpha),
    // K(alpha) = max(sigma_y + H alpha, residual): K is piecewise linear, so the return is on the branch
    // that holds at the end of the step (g(dgamma) falls monotonically: validate()).
    const double          mu = shear_, kappa = bulk_;
    const double          sigma_y = parameters_.yield_stress, residual = parameters_.residual_yield_stress;
    const double          volumetric = strain.trace();
    const Eigen::Matrix3d dev_strain = strain - volumetric / 3 * Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d s_trial    = 2 * mu * (dev_strain - committed.plastic_strain);
    const double          norm_trial = s_trial.norm();
    auto yield = [&](double alpha) { return std::max(sigma_y + parameters_.hardening_modulus * alpha, residual); };
    const double f_trial = norm_trial - std::sqrt(2.0 / 3.0) * yield(committed.equivalent_plastic_strain);

    State           next     = committed;
    double          dgamma   = 0;
    double          H        = parameters_.hardening_modulus; // the slope of K where the step ends
    Eigen::Matrix3d n        = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d s        = s_trial;
    if (f_trial > 0)
      {
        const double alpha = committed.equivalent_plastic_strain;
        if (H < 0 && sigma_y + H * alpha <= residual) // on the residual plateau already
          H = 0;
        dgamma = f_trial / (2 * mu + 2 * H / 3);
        if (H < 0 && sigma_y + H * (alpha + std::sqrt(2.0 / 3.0) * dgamma) < residual)
          {
            // the softening ends inside the step: the root is on the plateau, K = residual
            H      = 0;
            dgamma = (norm_trial - std::sqrt(2.0 / 3.0) * residual) / (2 * mu);
          }
        n      = s_trial / norm_trial;
        s      = s_trial - 2 * mu * dgamma * n;
        next.plastic_strain += dgamma * n;
        next.equivalent_plastic_strain += std::sqrt(2.0 / 3.0) * dgamma;
      }
    stress                = kappa * volumetric * Eigen::Matrix3d::Identity() + s;
    next.von_mises_stress = std::sqrt(1.5) * s.norm();

    if (tangent)
      {
        // eq. (3.3.10): C = kappa 1(x)1 + 2 mu theta I_dev - 2 mu theta_bar n(x)n,
        // theta = 1 - 2 mu dgamma / |s_trial|, theta_bar = 1 / (1 + H / (3 mu)) - (1 - theta).
        const double theta     = f_trial > 0 ? 1 - 2 * mu * dgamma / norm_trial : 1;
        const double theta_bar = f_trial > 0 ? 1 / (1 + H / (3 * mu)) - (1 - theta) : 0;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k)
              for (int l = 0; l < 3; ++l)
                {
                  const double dev = 0.5 * (kronecker(i, k) * kronecker(j, l) + kronecker(i, l) * kronecker(j, k)) -
                                     kronecker(i, j) * kronecker(k, l) / 3;
                  (*tangent)[index4<3>(i, j, k, l)] = kappa * kronecker(i, j) * kronecker(k, l) + 2 * mu * theta * dev -
                                                      2 * mu * theta_bar * n(i, j) * n(k, l);
                }
      }
    return next;
  }

  template <int dim>
  typename VonMisesModel<dim>::State VonMisesModel<dim>::update(const State &committed, const Tensor2<dim> &strain,
                                                                      Tensor2<dim> &stress, Tensor4<dim> *tangent) const
  {
    Tensor4<3>      tangent3;
    Eigen::Matrix3d stress3;
    const State     next = update(committed, embed_in_3d<dim>(strain), stress3, tangent ? &tangent3 : nullptr);
    stress               = in_plane<dim>(stress3);
    // Plane strain: eps_zz = 0 is held, so the in-plane block is the tangent.
    if (tangent)
      *tangent = in_plane<dim>(tangent3);
    return next;
  }

  template Eigen::MatrixXd isotropic_voigt_stiffness<2>(double, double);
  template Eigen::MatrixXd isotropic_voigt_stiffness<3>(double, double);
  template Tensor4<2>      tensor_from_voigt<2>(const Eigen::MatrixXd &);
  template Tensor4<3>      tensor_from_voigt<3>(const Eigen::MatrixXd &);
  template class LinearElasticMaterial<2>;
  template class LinearElasticMaterial<3>;
  template class NeoHookeanMaterial<2>;
  template class NeoHookeanMaterial<3>;
  template class VonMisesModel<2>;
  template class VonMisesModel<3>;
} // namespace fe2dem::coupling
