// Analytic materials: stresses against hand results, algorithmic tangents against central differences
// of the stress, the return map on the yield surface, commit/rollback semantics, input checks; the
// neo-Hookean solid and the finite-strain tensors of coupling/finite_strain.h.
#include <fe2dem/coupling/analytic_materials.h>
#include <fe2dem/coupling/finite_strain.h>
#include <fe2dem/micro/types.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace fe2dem::coupling;

namespace
{
  template <int dim>
  Tensor2<dim> symmetric_strain(const std::array<double, 6> &v)
  {
    // v: xx, yy, zz, yz, xz, xy (tensor components); 2D uses xx, yy, xy.
    Tensor2<dim> e{};
    e[index2<dim>(0, 0)] = v[0];
    e[index2<dim>(1, 1)] = v[1];
    e[index2<dim>(0, 1)] = e[index2<dim>(1, 0)] = v[5];
    if constexpr (dim == 3)
      {
        e[index2<dim>(2, 2)] = v[2];
        e[index2<dim>(1, 2)] = e[index2<dim>(2, 1)] = v[3];
        e[index2<dim>(0, 2)] = e[index2<dim>(2, 0)] = v[4];
      }
    return e;
  }

  /// Max over (ij, kl) of |C_ijkl - central difference of sigma_ij in the symmetric direction kl|,
  /// relative to the largest tangent entry. The material is rolled back between probes.
  template <int dim>
  double tangent_error(MaterialEvaluator<dim> &m, const Tensor2<dim> &strain, double h)
  {
    std::vector<MaterialResponse<dim>> base, plus, minus;
    m.evaluate({{MaterialPointId{1, 0}, strain}}, true, base);
    double err = 0, scale = 0;
    for (double c : base[0].tangent)
      scale = std::max(scale, std::abs(c));
    for (int k = 0; k < dim; ++k)
      for (int l = k; l < dim; ++l)
        {
          Tensor2<dim> ep = strain, em = strain;
          const double dk = k == l ? h : h / 2; // symmetric perturbation: d eps_kl = d eps_lk
          ep[index2<dim>(k, l)] += dk;
          em[index2<dim>(k, l)] -= dk;
          if (k != l)
            {
              ep[index2<dim>(l, k)] += dk;
              em[index2<dim>(l, k)] -= dk;
            }
          m.evaluate({{MaterialPointId{1, 0}, ep}}, false, plus);
          m.evaluate({{MaterialPointId{1, 0}, em}}, false, minus);
          for (int ij = 0; ij < dim * dim; ++ij)
            {
              const double fd    = (plus[0].stress[ij] - minus[0].stress[ij]) / (2 * h);
              const double exact = base[0].tangent[ij * dim * dim + k * dim + l];
              err = std::max(err, std::abs(fd - exact) / scale);
            }
        }
    m.rollback();
    return err;
  }
} // namespace

TEST(LinearElastic, IsotropicStressIsLameFormula)
{
  const double         E = 200e9, nu = 0.25, lambda = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu));
  LinearElasticMaterial<3> m(isotropic_voigt_stiffness<3>(E, nu));
  const auto           e = symmetric_strain<3>({1e-3, -2e-4, 5e-4, 3e-4, -1e-4, 2e-4});
  std::vector<MaterialResponse<3>> r;
  m.evaluate({{MaterialPointId{7, 1}, e}}, true, r);
  const double tr = 1e-3 - 2e-4 + 5e-4;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(r[0].stress[index2<3>(i, j)], lambda * tr * (i == j) + 2 * mu * e[index2<3>(i, j)], 1e-6 * E * 1e-3);
}

TEST(LinearElastic, AnisotropicVoigtInputMatchesIsotropicAndTangentIsExact)
{
  // A transversely anisotropic-looking full matrix (symmetric positive definite).
  Eigen::MatrixXd v(3, 3);
  v << 30e9, 8e9, 2e9, 8e9, 20e9, -1e9, 2e9, -1e9, 6e9;
  LinearElasticMaterial<2> m(v);
  const auto               e = symmetric_strain<2>({1e-3, 2e-4, 0, 0, 0, -3e-4});
  std::vector<MaterialResponse<2>> r;
  m.evaluate({{MaterialPointId{1, 0}, e}}, true, r);
  // sigma_xx = C11 e_xx + C12 e_yy + C13 gamma_xy with gamma_xy = 2 e_xy.
  EXPECT_NEAR(r[0].stress[0], 30e9 * 1e-3 + 8e9 * 2e-4 + 2e9 * (-6e-4), 1e-3);
  EXPECT_NEAR(r[0].stress[1], r[0].stress[2], 1e-9); // symmetric
  EXPECT_NEAR(r[0].stress[1], 2e9 * 1e-3 - 1e9 * 2e-4 + 6e9 * (-6e-4), 1e-3);
  EXPECT_LT(tangent_error<2>(m, e, 1e-6), 1e-9);
}

TEST(LinearElastic, RejectsNonSymmetricOrIndefiniteStiffness)
{
  Eigen::MatrixXd v = isotropic_voigt_stiffness<2>(1e9, 0.3);
  v(0, 2)           = 1e8;
  EXPECT_THROW(LinearElasticMaterial<2>{v}, fe2dem::base::InputError);
  v = -isotropic_voigt_stiffness<2>(1e9, 0.3);
  EXPECT_THROW(LinearElasticMaterial<2>{v}, fe2dem::base::InputError);
  EXPECT_THROW(LinearElasticMaterial<3>{Eigen::MatrixXd::Identity(3, 3)}, fe2dem::base::InputError);
  EXPECT_THROW(isotropic_voigt_stiffness<3>(1e9, 0.5), fe2dem::base::InputError);
  EXPECT_THROW(isotropic_voigt_stiffness<3>(-1e9, 0.2), fe2dem::base::InputError);
}

class VonMises : public ::testing::Test
{
protected:
  VonMisesParameters p{200e9, 0.3, 250e6, 2e9};
};

TEST_F(VonMises, ReturnMapLandsOnTheHardenedYieldSurface)
{
  VonMisesMaterial<3> m(p);
  m.setup({MaterialPointId{1, 0}});
  std::vector<MaterialResponse<3>> r;
  const auto e = symmetric_strain<3>({5e-3, -1e-3, -1e-3, 1e-3, 0, 2e-3});
  m.evaluate({{MaterialPointId{1, 0}, e}}, false, r);
  m.commit();
  std::vector<double> d;
  m.diagnostics({MaterialPointId{1, 0}}, d);
  ASSERT_GT(d[0], 0); // yielded
  // q = sqrt(3/2)|s| equals the current yield stress sigma_y + H alpha (Box 3.2, consistency f = 0).
  EXPECT_NEAR(d[1], p.yield_stress + p.hardening_modulus * d[0], 1e-9 * p.yield_stress);
}

TEST_F(VonMises, UniaxialStressHardeningSlope)
{
  // Uniaxial stress by hand (lateral strains solved by a secant iteration): beyond yield the slope
  // d sigma / d eps is E H / (E + H) (linear isotropic hardening, e.g. Simo & Hughes 1998, eq. 1.2.13).
  VonMisesMaterial<3> m(p);
  m.setup({MaterialPointId{1, 0}});
  auto uniaxial = [&](double exx) {
    double lateral = -p.poisson_ratio * exx;
    std::vector<MaterialResponse<3>> r;
    for (int it = 0; it < 100; ++it)
      {
        m.evaluate({{MaterialPointId{1, 0}, symmetric_strain<3>({exx, lateral, lateral, 0, 0, 0})}}, true, r);
        const double syy = r[0].stress[index2<3>(1, 1)];
        const double k   = r[0].tangent[index4<3>(1, 1, 1, 1)] + r[0].tangent[index4<3>(1, 1, 2, 2)];
        lateral -= syy / k;
        if (std::abs(syy) < 1e-6)
          break;
      }
    m.commit();
    return r[0].stress[0];
  };
  const double s1 = uniaxial(4e-3), s2 = uniaxial(5e-3);
  EXPECT_NEAR((s2 - s1) / 1e-3, p.youngs_modulus * p.hardening_modulus / (p.youngs_modulus + p.hardening_modulus), 1e-6 * p.youngs_modulus);
}

TEST_F(VonMises, AlgorithmicTangentMatchesCentralDifferences)
{
  for (int dim3 = 0; dim3 < 2; ++dim3)
    {
      const auto elastic = std::array<double, 6>{2e-4, -1e-4, 0, 0, 0, 1e-4};
      const auto plastic = std::array<double, 6>{6e-3, -2e-3, -1e-3, 1e-3, 5e-4, 3e-3};
      if (dim3)
        {
          VonMisesMaterial<3> m(p);
          m.setup({MaterialPointId{1, 0}});
          EXPECT_LT(tangent_error<3>(m, symmetric_strain<3>(elastic), 1e-7), 1e-7);
          EXPECT_LT(tangent_error<3>(m, symmetric_strain<3>(plastic), 1e-7), 1e-6);
        }
      else
        {
          VonMisesMaterial<2> m(p);
          m.setup({MaterialPointId{1, 0}});
          EXPECT_LT(tangent_error<2>(m, symmetric_strain<2>(elastic), 1e-7), 1e-7);
          EXPECT_LT(tangent_error<2>(m, symmetric_strain<2>(plastic), 1e-7), 1e-6);
        }
    }
}

TEST_F(VonMises, RollbackForgetsTheTrialAndCommitKeepsIt)
{
  VonMisesMaterial<2> m(p);
  m.setup({MaterialPointId{1, 0}, MaterialPointId{2, 3}});
  std::vector<MaterialResponse<2>> r;
  std::vector<double>              d;
  m.evaluate({{MaterialPointId{2, 3}, symmetric_strain<2>({8e-3, 0, 0, 0, 0, 0})}}, false, r);
  m.rollback();
  m.diagnostics({MaterialPointId{2, 3}}, d);
  EXPECT_EQ(d[0], 0.0);
  m.evaluate({{MaterialPointId{2, 3}, symmetric_strain<2>({8e-3, 0, 0, 0, 0, 0})}}, false, r);
  m.commit();
  m.diagnostics({MaterialPointId{1, 0}, MaterialPointId{2, 3}}, d);
  EXPECT_EQ(d[0], 0.0);
  EXPECT_GT(d[2], 0.0);
  // Unloading to zero strain leaves a residual stress (the plastic strain is kept).
  m.evaluate({{MaterialPointId{2, 3}, symmetric_strain<2>({0, 0, 0, 0, 0, 0})}}, false, r);
  EXPECT_GT(std::abs(r[0].stress[0]), 1e6);
}

TEST_F(VonMises, RejectsBadParameters)
{
  EXPECT_THROW(VonMisesMaterial<3>(VonMisesParameters{200e9, 0.3, -1, 0}), fe2dem::base::InputError);
  EXPECT_THROW(VonMisesMaterial<3>(VonMisesParameters{200e9, 0.3, 1e6, -1e12}), fe2dem::base::InputError);
}

TEST(VonMisesSoftening, TheYieldStressSoftensLinearlyToTheResidualWithTheAlgorithmicTangent)
{
  // Linear softening (issue 26's analytic softening material): in simple shear, committed step by step,
  // q = sqrt(3/2)|s| follows K(alpha) = max(sigma_y + H alpha, residual) once yielded, falls, and ends on
  // the residual; the algorithmic tangent (Simo & Hughes 1998, eq. 3.3.10 with the slope of the branch
  // the step ends on) equals central differences on the softening branch and on the plateau.
  const VonMisesParameters p{200e9, 0.3, 250e6, -2e10, 100e6};
  VonMisesMaterial<3>      m(p);
  m.setup({MaterialPointId{1, 0}});
  std::vector<MaterialResponse<3>> r;
  std::vector<double>              d;
  double                           previous_q = 0, peak = 0;
  bool                             fell = false;
  Tensor2<3>                       at_softening{}, at_plateau{};
  for (int k = 1; k <= 40; ++k)
    {
      const double gamma = 5e-4 * k;
      const auto   e     = symmetric_strain<3>({0, 0, 0, 0.5 * gamma, 0, 0});
      m.evaluate({{MaterialPointId{1, 0}, e}}, false, r);
      m.commit();
      m.diagnostics({MaterialPointId{1, 0}}, d);
      const double alpha = d[0], q = d[1];
      if (alpha > 0)
        EXPECT_NEAR(q, std::max(p.yield_stress + p.hardening_modulus * alpha, p.residual_yield_stress), 1e-9 * p.yield_stress) << k;
      fell = fell || q < previous_q - 1e3;
      peak = std::max(peak, q);
      previous_q = q;
      if (alpha > 1e-3 && alpha < 5e-3)
        at_softening = e;
      if (alpha > 1e-2)
        at_plateau = e;
    }
  EXPECT_TRUE(fell);
  EXPECT_LE(peak, p.yield_stress * (1 + 1e-12)); // never above the initial yield stress
  EXPECT_GT(peak, 0.95 * p.yield_stress);
  EXPECT_NEAR(previous_q, p.residual_yield_stress, 1e-9 * p.yield_stress);
  // tangents from a committed softening state: a step that stays softening, one that reaches the plateau
  VonMisesMaterial<3> soft(p);
  soft.setup({MaterialPointId{1, 0}});
  soft.evaluate({{MaterialPointId{1, 0}, at_softening}}, false, r);
  soft.commit();
  Tensor2<3> further = at_softening, beyond = at_plateau;
  further[index2<3>(0, 1)] += 2e-4, further[index2<3>(1, 0)] += 2e-4;
  further[0] += 1e-4;
  EXPECT_LT(tangent_error<3>(soft, further, 1e-8), 1e-5);
  beyond[0] += 1e-4;
  EXPECT_LT(tangent_error<3>(soft, beyond, 1e-8), 1e-5);
  // a softening steeper than -3 mu has no unique return; a residual above the yield stress is no softening
  EXPECT_THROW(VonMisesMaterial<3>(VonMisesParameters{200e9, 0.3, 250e6, -3e11, 0}), fe2dem::base::InputError);
  EXPECT_THROW(VonMisesMaterial<3>(VonMisesParameters{200e9, 0.3, 250e6, -2e10, 300e6}), fe2dem::base::InputError);
  EXPECT_THROW(VonMisesMaterial<3>(VonMisesParameters{200e9, 0.3, 250e6, -2e10, -1}), fe2dem::base::InputError);
}

namespace
{
  /// A von Mises point that does not tell its algorithmic tangent: LocalPool has to probe it.
  class ProbedVonMisesPoint
  {
  public:
    explicit ProbedVonMisesPoint(const VonMisesModel<2> &model) : point_(model) {}
    PointAnswer<2>  apply(const Tensor2<2> &e) { return point_.apply(e); }
    PointAnswer<2>  probe(const Tensor2<2> &e) const { return point_.probe(e); }
    void            commit() { point_.commit(); }
    void            rollback() { point_.rollback(); }
    Tensor4<2>      affine_tangent() const { return point_.affine_tangent(); }
    std::vector<char> save() const { return point_.save(); }
    void            load(const std::vector<char> &b) { point_.load(b); }
    static std::vector<std::string> diagnostic_names() { return VonMisesPoint<2>::diagnostic_names(); }
    void            diagnostics(double *v) const { point_.diagnostics(v); }

  private:
    VonMisesPoint<2> point_;
  };
} // namespace

TEST_F(VonMises, LocalPoolProbesAPointWithoutAnAlgorithmicTangent)
{
  const VonMisesModel<2>               model(p);
  LocalPool<2, ProbedVonMisesPoint>    probed("probed von mises", [&](const MaterialPointId &) { return ProbedVonMisesPoint(model); });
  VonMisesMaterial<2>                  exact(p);
  const std::vector<MaterialPointId>   ids{{1, 0}, {4, 2}};
  probed.setup(ids);
  exact.setup(ids);
  std::vector<MaterialResponse<2>> a, b;
  const auto strain = symmetric_strain<2>({6e-3, -2e-3, 0, 0, 0, 3e-3});
  for (auto *m : std::initializer_list<MaterialEvaluator<2> *>{&probed, &exact})
    m->evaluate({{ids[1], strain}}, false, a), m->commit();
  const auto next = symmetric_strain<2>({7e-3, -2e-3, 0, 0, 0, 3.5e-3});
  probed.evaluate({{ids[1], next}, {ids[0], next}}, true, a);
  exact.evaluate({{ids[1], next}, {ids[0], next}}, true, b);
  double scale = 0;
  for (double c : b[0].tangent)
    scale = std::max(scale, std::abs(c));
  for (int k = 0; k < 2; ++k)
    {
      EXPECT_EQ(a[k].stress, b[k].stress);
      for (std::size_t c = 0; c < a[k].tangent.size(); ++c)
        EXPECT_NEAR(a[k].tangent[c], b[k].tangent[c], 1e-6 * scale) << "point " << k << ", entry " << c;
    }
  // point {4, 2} has yielded, {1, 0} has not: their tangents differ, and the probed ones say so
  EXPECT_GT(std::abs(a[0].tangent[0] - a[1].tangent[0]), 1e-3 * scale);
  EXPECT_THROW(probed.evaluate({{MaterialPointId{9, 9}, next}}, false, a), std::logic_error);
}

namespace
{
  /// A neo-Hookean point for probed_tangent: its input is H = F - I, its answer P.
  template <int dim>
  struct NeoHookeanProbePoint
  {
    const NeoHookeanMaterial<dim> *model;
    PointAnswer<dim>               probe(const Tensor2<dim> &H) const
    {
      PointAnswer<dim> a;
      model->first_piola(deformation_gradient<dim>(H), a.stress, nullptr);
      a.work = 1;
      return a;
    }
    Tensor4<dim> affine_tangent() const { return {}; }
  };

  template <int dim>
  Matrix<dim> some_deformation()
  {
    Matrix<dim> F;
    if constexpr (dim == 2)
      F << 1.2, 0.3, -0.1, 0.9;
    else
      F << 1.2, 0.3, 0.0, -0.1, 0.9, 0.2, 0.1, -0.05, 1.1;
    return F;
  }

  template <int dim>
  void check_neo_hookean()
  {
    NeoHookeanMaterial<dim> m(1e7, 0.3);
    const Matrix<dim>       F = some_deformation<dim>();
    Tensor2<dim>            P;
    Tensor4<dim>            A;
    m.first_piola(F, P, &A);
    // The exact dP/dF against central differences of P, and the same from the finite-strain probes
    // of fd_tangent.h (forward, 4 or 9 of them).
    Tensor4<dim> fd{};
    const double h = 1e-6;
    for (int k = 0; k < dim; ++k)
      for (int l = 0; l < dim; ++l)
        {
          Matrix<dim> dF = Matrix<dim>::Zero();
          dF(k, l)       = h;
          Tensor2<dim> plus, minus;
          m.first_piola(F + dF, plus, nullptr);
          m.first_piola(F - dF, minus, nullptr);
          set_gradient_column<dim>(fd, k, l, plus, minus, 2 * h);
        }
    EXPECT_LT(relative_difference<dim>(A, fd), 1e-8);
    EXPECT_LT(major_asymmetry<dim>(A), 1e-14); // hyperelastic: A_iJkL = A_kLiJ

    const NeoHookeanProbePoint<dim> point{&m};
    const Tensor2<dim>              H = to_tensor2<dim>(F - Matrix<dim>::Identity());
    ProbeStatistics                 stats;
    const Tensor4<dim>              probed = probed_tangent<dim>(point, H, P, 1e-7, FiniteDifference::central, 0.0,
                                                                 stats, Kinematics::finite_strain);
    EXPECT_EQ(stats.probes, 2 * dim * dim);
    EXPECT_LT(relative_difference<dim>(probed, A), 1e-7);

    // Objectivity: P(Q F) = Q P(F) for a rotation Q; the Cauchy stress of P is symmetric.
    const double angle = 0.7;
    Matrix<dim>  Q     = Matrix<dim>::Identity();
    Q(0, 0) = Q(1, 1) = std::cos(angle);
    Q(0, 1)           = -std::sin(angle);
    Q(1, 0)           = std::sin(angle);
    Tensor2<dim> P_turned;
    m.first_piola(Q * F, P_turned, nullptr);
    EXPECT_LT((to_matrix<dim>(P_turned) - Q * to_matrix<dim>(P)).norm(), 1e-12 * to_matrix<dim>(P).norm());
    const Matrix<dim> sigma = to_matrix<dim>(P) * F.transpose();
    EXPECT_LT((sigma - sigma.transpose()).norm(), 1e-12 * sigma.norm());
    EXPECT_LT((to_matrix<dim>(first_piola_from_cauchy<dim>(to_matrix<dim>(cauchy_from_first_piola<dim>(P, F)), F)) -
               to_matrix<dim>(P))
                .norm(),
              1e-12 * to_matrix<dim>(P).norm());

    // At F = I, P = 0 and A is the small-strain stiffness on symmetric directions; the small-strain
    // kinematics give that linear elasticity.
    Tensor4<dim> A0;
    m.first_piola(Matrix<dim>::Identity(), P, &A0);
    EXPECT_LT(to_matrix<dim>(P).norm(), 1e-6);
    LinearElasticMaterial<dim> linear(isotropic_voigt_stiffness<dim>(1e7, 0.3));
    EXPECT_LT(relative_difference<dim>(A0, linear.stiffness()), 1e-12);
    const Tensor2<dim>               strain = symmetric_strain<dim>({1e-3, -2e-4, 3e-4, 1e-4, -2e-4, 5e-4});
    std::vector<MaterialResponse<dim>> small, reference;
    m.evaluate({{MaterialPointId{}, strain}}, true, small);
    linear.evaluate({{MaterialPointId{}, strain}}, true, reference);
    EXPECT_EQ(small[0].stress, reference[0].stress);
    EXPECT_EQ(small[0].tangent, reference[0].tangent);

    // An inverted element fails, named; finite strain is the material's own choice.
    m.set_kinematics(Kinematics::finite_strain);
    Tensor2<dim> inverted{};
    inverted[0] = -2; // F_xx = -1
    std::vector<MaterialResponse<dim>> r;
    m.evaluate({{MaterialPointId{}, inverted}}, true, r);
    EXPECT_EQ(r[0].status, MaterialStatus::failed);
    EXPECT_NE(r[0].message.find("det F"), std::string::npos);
  }
} // namespace

TEST(NeoHookean, ExactTangentProbedTangentObjectivityAndSmallStrainLimitIn2D) { check_neo_hookean<2>(); }
TEST(NeoHookean, ExactTangentProbedTangentObjectivityAndSmallStrainLimitIn3D) { check_neo_hookean<3>(); }

TEST(NeoHookean, MaterialsWithoutAFiniteStrainFormRefuseIt)
{
  LinearElasticMaterial<2> linear(isotropic_voigt_stiffness<2>(1e7, 0.3));
  EXPECT_THROW(linear.set_kinematics(Kinematics::finite_strain), fe2dem::base::InputError);
  EXPECT_NO_THROW(linear.set_kinematics(Kinematics::small_strain));
  VonMisesMaterial<3> plastic(VonMisesParameters{1e7, 0.3, 1e5, 0});
  EXPECT_THROW(plastic.set_kinematics(Kinematics::finite_strain), fe2dem::base::InputError);
}

TEST(FiniteStrainTensors, TheSpatialToPiolaTangentTurnsAStressWithARotation)
{
  // A pre-stressed material with no stiffness (c = 0) turned rigidly: sigma(Q) = Q sigma0 Q^T, so
  // P(Q) = Q sigma0 and dP/dF at F = I along a skew W is W sigma0 (Jaumann rate, derived in
  // finite_strain.h); a spin-free stretch along d gives J (tr(d) sigma0 - sigma0 d) (c = 0).
  Matrix<3> sigma0;
  sigma0 << -3, 1, 0.5, 1, -2, 0.2, 0.5, 0.2, -1;
  const Tensor4<3> A = piola_tangent_from_spatial<3>(Tensor4<3>{}, sigma0, Matrix<3>::Identity());
  Matrix<3>        W;
  W << 0, -0.3, 0.2, 0.3, 0, -0.1, -0.2, 0.1, 0;
  Matrix<3> d;
  d << 0.1, 0.05, 0, 0.05, -0.2, 0.03, 0, 0.03, 0.4;
  auto apply = [&](const Matrix<3> &dF) {
    Matrix<3> r = Matrix<3>::Zero();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k)
          for (int l = 0; l < 3; ++l)
            r(i, j) += A[index4<3>(i, j, k, l)] * dF(k, l);
    return r;
  };
  EXPECT_LT((apply(W) - W * sigma0).norm(), 1e-14);
  EXPECT_LT((apply(d) - (d.trace() * sigma0 - sigma0 * d)).norm(), 1e-14);
  // Against differences of the exact P(exp(h W)) = exp(hW) sigma0, away from F = I too: at F1 = Q0 U.
  const Matrix<3> F1 = some_deformation<3>();
  const Tensor4<3> A1 = piola_tangent_from_spatial<3>(Tensor4<3>{}, sigma0, F1);
  const double     h  = 1e-6;
  // along dF = W F1 (a spin l = W): sigma turns, (I + hW) sigma0 (I - hW) to first order, J fixed
  const Matrix<3> dF = W * F1;
  Matrix<3>       r  = Matrix<3>::Zero();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l)
          r(i, j) += A1[index4<3>(i, j, k, l)] * dF(k, l);
  const Matrix<3> plus  = to_matrix<3>(first_piola_from_cauchy<3>(
                   (Matrix<3>::Identity() + h * W) * sigma0 * (Matrix<3>::Identity() - h * W), (Matrix<3>::Identity() + h * W) * F1)),
                  minus = to_matrix<3>(first_piola_from_cauchy<3>(
                   (Matrix<3>::Identity() - h * W) * sigma0 * (Matrix<3>::Identity() + h * W), (Matrix<3>::Identity() - h * W) * F1));
  EXPECT_LT((r - (plus - minus) / (2 * h)).norm(), 1e-8 * sigma0.norm());
}

TEST(FiniteStrainTensors, TheFloorOfAPiolaTangentRaisesItsMaterialStiffnessOnly)
{
  // A = piola_tangent_from_spatial(c0, sigma, F) with c0 of one soft mode: the floor must give the A
  // of the floored c0 (the same sigma and F), so the geometric terms stay as they were.
  Matrix<2> sigma;
  sigma << -1e5, 2e4, 2e4, -7e4;
  Matrix<2> F;
  F << 1.05, 0.1, -0.02, 0.97;
  Tensor4<2> c0 = tensor_from_voigt<2>(isotropic_voigt_stiffness<2>(1e7, 0.3));
  for (int i = 0; i < 2; ++i) // a near-singular shear: c_xyxy from 3.8e6 to 1e3
    for (int j = 0; j < 2; ++j)
      c0[index4<2>(i, 1 - i, j, 1 - j)] = 1e3;
  Tensor4<2> floored = c0;
  ASSERT_TRUE(floor_tangent_eigenvalues<2>(floored, 0.02));
  Tensor4<2>         A        = piola_tangent_from_spatial<2>(c0, sigma, F);
  const Tensor4<2>   expected = piola_tangent_from_spatial<2>(floored, sigma, F);
  const Tensor2<2>   P        = first_piola_from_cauchy<2>(sigma, F);
  const Tensor2<2>   H        = to_tensor2<2>(F - Matrix<2>::Identity());
  ASSERT_TRUE(floor_piola_tangent_eigenvalues<2>(A, P, H, 0.02));
  EXPECT_LT(relative_difference<2>(A, expected), 1e-12);
  Tensor4<2> stiff = piola_tangent_from_spatial<2>(tensor_from_voigt<2>(isotropic_voigt_stiffness<2>(1e7, 0.3)), sigma, F);
  EXPECT_FALSE(floor_piola_tangent_eigenvalues<2>(stiff, P, H, 0.02)); // nothing below the floor
}
