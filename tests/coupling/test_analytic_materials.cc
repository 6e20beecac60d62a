// Analytic materials: stresses against hand results, algorithmic tangents against central differences
// of the stress, the return map on the yield surface, commit/rollback semantics, input checks.
#include <fe2dem/coupling/analytic_materials.h>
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
  EXPECT_THROW(VonMisesMaterial<3>(VonMisesParameters{200e9, 0.3, 1e6, -1}), fe2dem::base::InputError);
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
