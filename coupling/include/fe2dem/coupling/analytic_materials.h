// Analytic materials behind the material-point interface: linear elasticity (isotropic or fully
// anisotropic) and von Mises plasticity with linear isotropic hardening and its algorithmic tangent.
// They let the macro solver, its tests and the finite-difference tangent be checked without DEM.
// 2D is plane strain: eps_zz = 0, the in-plane components are returned.
#pragma once

#include <fe2dem/coupling/local_pool.h>
#include <fe2dem/coupling/material.h>

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <cstring>
#include <stdexcept>

namespace fe2dem::coupling
{
  /// Voigt order 3D: xx, yy, zz, yz, xz, xy; 2D (plane strain): xx, yy, xy. Engineering shear strains.
  template <int dim>
  constexpr int n_voigt = dim == 2 ? 3 : 6;

  /// The plane-strain (2D) or full (3D) Voigt stiffness of an isotropic solid.
  template <int dim>
  Eigen::MatrixXd isotropic_voigt_stiffness(double youngs_modulus, double poisson_ratio);

  /// Minor-symmetric C_ijkl from a Voigt stiffness with engineering shear strains.
  template <int dim>
  Tensor4<dim> tensor_from_voigt(const Eigen::MatrixXd &voigt);

  template <int dim>
  class LinearElasticMaterial : public MaterialEvaluator<dim>
  {
  public:
    /// Throws InputError unless the matrix is n_voigt x n_voigt, symmetric and positive definite.
    explicit LinearElasticMaterial(const Eigen::MatrixXd &voigt_stiffness);

    std::string name() const override { return "linear elastic"; }
    void        setup(const std::vector<MaterialPointId> &) override {}
    void        evaluate(const std::vector<MaterialRequest<dim>> &requests, bool need_tangent,
                         std::vector<MaterialResponse<dim>> &responses) override;
    void        commit() override {}
    void        rollback() override {}

    const Tensor4<dim> &stiffness() const { return stiffness_; }

  private:
    Tensor4<dim> stiffness_;
  };

  /// Compressible neo-Hookean solid, Psi = mu/2 (I1 - 3 - 2 ln J) + lambda/2 (ln J)^2 (Bonet & Wood,
  /// Nonlinear Continuum Mechanics for FEA, 2nd ed. 2008, Sec. 6.4.3): with finite strain P = mu (F -
  /// F^-T) + lambda ln J F^-T and its exact dP/dF; with small strain its linearisation at F = I, linear
  /// elasticity with the same Lame constants. lambda and mu from Young's modulus and Poisson's ratio.
  template <int dim>
  class NeoHookeanMaterial : public MaterialEvaluator<dim>
  {
  public:
    /// Throws InputError naming the parameter when a value is out of range.
    NeoHookeanMaterial(double youngs_modulus, double poisson_ratio);

    std::string name() const override { return "neo-hookean"; }
    void        setup(const std::vector<MaterialPointId> &) override {}
    /// A request whose F has det F <= 0 fails (no stress: the element inverted).
    void        evaluate(const std::vector<MaterialRequest<dim>> &requests, bool need_tangent,
                         std::vector<MaterialResponse<dim>> &responses) override;
    void        commit() override {}
    void        rollback() override {}

    /// P and A_iJkL = dP_iJ/dF_kL at F (det F > 0).
    void first_piola(const Matrix<dim> &F, Tensor2<dim> &P, Tensor4<dim> *A) const;

  protected:
    void accept_kinematics(Kinematics) override {} // both

  private:
    double                     lambda_, mu_;
    LinearElasticMaterial<dim> linearised_; ///< the small-strain form
  };

  struct VonMisesParameters
  {
    double youngs_modulus    = 0;
    double poisson_ratio     = 0;
    double yield_stress      = 0; ///< initial uniaxial yield stress
    double hardening_modulus = 0; ///< linear isotropic hardening, d sigma_y / d (equivalent plastic strain)
    /// With a negative hardening modulus (linear softening, > -3 shear modulus) the yield stress falls to
    /// this and stays there (0 <= residual <= yield stress).
    double residual_yield_stress = 0;
    void   validate() const;
  };

  /// Radial return with the consistent tangent: Simo & Hughes, Computational Inelasticity (1998),
  /// Box 3.2 (return map) and eq. (3.3.9)-(3.3.10) (algorithmic tangent), with the yield stress
  /// K(alpha) = max(sigma_y + H alpha, residual) (linear softening for H < 0, issue 26). The model only:
  /// its points (VonMisesPoint) keep the states.
  template <int dim>
  class VonMisesModel
  {
  public:
    /// Throws InputError naming the parameter when a value is out of range.
    explicit VonMisesModel(const VonMisesParameters &parameters);

    struct State
    {
      Eigen::Matrix3d plastic_strain = Eigen::Matrix3d::Zero();
      double          equivalent_plastic_strain = 0;
      double          von_mises_stress          = 0;
    };

    /// One return map from a committed state.
    State update(const State &committed, const Eigen::Matrix3d &strain, Eigen::Matrix3d &stress,
                 Tensor4<3> *tangent) const;
    /// The same for a dim x dim strain (plane strain in 2D), stress and tangent in dim.
    State update(const State &committed, const Tensor2<dim> &strain, Tensor2<dim> &stress, Tensor4<dim> *tangent) const;

  private:
    VonMisesParameters parameters_;
    double             bulk_, shear_;
  };

  /// A von Mises material point: its committed and trial states (the Point concept of
  /// coupling/local_pool.h and coupling/point_pool.h).
  template <int dim>
  class VonMisesPoint
  {
  public:
    using State = typename VonMisesModel<dim>::State;

    explicit VonMisesPoint(const VonMisesModel<dim> &model) : model_(model) {}

    PointAnswer<dim> apply(const Tensor2<dim> &strain)
    {
      PointAnswer<dim> a;
      trial_        = model_.update(committed_, strain, a.stress, nullptr);
      trial_strain_ = strain;
      a.work        = 1;
      return a;
    }
    PointAnswer<dim> probe(const Tensor2<dim> &strain) const
    {
      PointAnswer<dim> a;
      model_.update(committed_, strain, a.stress, nullptr);
      a.work = 1;
      return a;
    }
    PointAnswer<dim> committed_answer() const
    {
      PointAnswer<dim> a;
      model_.update(committed_, committed_strain_, a.stress, nullptr);
      return a;
    }
    void commit()
    {
      committed_        = trial_;
      committed_strain_ = trial_strain_;
    }
    void rollback()
    {
      trial_        = committed_;
      trial_strain_ = committed_strain_;
    }
    /// The elastic stiffness (the affine tangent of this model).
    Tensor4<dim> affine_tangent() const
    {
      Tensor2<dim> s;
      Tensor4<dim> c;
      model_.update(State{}, Tensor2<dim>{}, s, &c);
      return c;
    }
    /// The algorithmic tangent (Simo & Hughes eq. 3.3.10) at a strain from the committed state.
    Tensor4<dim> algorithmic_tangent(const Tensor2<dim> &strain) const
    {
      Tensor2<dim> s;
      Tensor4<dim> c;
      model_.update(committed_, strain, s, &c);
      return c;
    }

    /// The committed state: plastic strain (9), equivalent plastic strain, von Mises stress, strain.
    std::vector<char> save() const
    {
      std::array<double, n_saved> v;
      std::copy(committed_.plastic_strain.data(), committed_.plastic_strain.data() + 9, v.begin());
      v[9]  = committed_.equivalent_plastic_strain;
      v[10] = committed_.von_mises_stress;
      std::copy(committed_strain_.begin(), committed_strain_.end(), v.begin() + 11);
      std::vector<char> b(sizeof v);
      std::memcpy(b.data(), v.data(), sizeof v);
      return b;
    }
    /// Throws std::runtime_error unless the bytes are a state save() wrote.
    void load(const std::vector<char> &b)
    {
      std::array<double, n_saved> v;
      if (b.size() != sizeof v)
        throw std::runtime_error("von mises material: a saved point state has the wrong size (from another build?)");
      std::memcpy(v.data(), b.data(), sizeof v);
      std::copy(v.begin(), v.begin() + 9, committed_.plastic_strain.data());
      committed_.equivalent_plastic_strain = v[9];
      committed_.von_mises_stress          = v[10];
      std::copy(v.begin() + 11, v.end(), committed_strain_.begin());
      trial_        = committed_;
      trial_strain_ = committed_strain_;
    }

    static std::vector<std::string> diagnostic_names() { return {"equivalent_plastic_strain", "von_mises_stress"}; }
    void                            diagnostics(double *values) const
    {
      values[0] = committed_.equivalent_plastic_strain;
      values[1] = committed_.von_mises_stress;
    }

  private:
    static constexpr std::size_t n_saved = 11 + dim * dim;
    VonMisesModel<dim>           model_;
    State                        committed_, trial_;
    Tensor2<dim>                 committed_strain_{}, trial_strain_{};
  };

  /// Von Mises points on this rank's cells, each with its algorithmic tangent.
  template <int dim>
  class VonMisesMaterial : public LocalPool<dim, VonMisesPoint<dim>>
  {
  public:
    explicit VonMisesMaterial(const VonMisesParameters &parameters)
      : LocalPool<dim, VonMisesPoint<dim>>("von mises",
                                           [model = VonMisesModel<dim>(parameters)](const MaterialPointId &) {
                                             return VonMisesPoint<dim>(model);
                                           })
    {}
    /// With the yield and residual yield stresses scaled at each point by yield_factor(x) > 0 (an
    /// imperfection: Material/yield stress factor).
    VonMisesMaterial(const VonMisesParameters &parameters, std::function<double(const std::array<double, 3> &)> yield_factor)
      : LocalPool<dim, VonMisesPoint<dim>>(
          "von mises",
          typename LocalPool<dim, VonMisesPoint<dim>>::PlacedFactory(
            [parameters, yield_factor](const MaterialPointId &, const std::array<double, 3> &x) {
              const double f = yield_factor(x);
              if (!(f > 0) || !std::isfinite(f))
                throw base::InputError("Material/yield stress factor: " + std::to_string(f) + " at (" + std::to_string(x[0]) +
                                       ", " + std::to_string(x[1]) + ", " + std::to_string(x[2]) + ") (allowed > 0)");
              VonMisesParameters scaled = parameters;
              scaled.yield_stress *= f;
              scaled.residual_yield_stress *= f;
              return VonMisesPoint<dim>(VonMisesModel<dim>(scaled));
            }))
    {}
  };
} // namespace fe2dem::coupling
