// The contact network's relaxed tangent (micro/network_tangent.h): against a closed form on a lattice
// with pre-stress, against central finite differences of relaxed RVE answers on random packings.
#include "test_helpers.h"

#include <fe2dem/micro/network_tangent.h>
#include <fe2dem/micro/rve.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace fe2dem::micro;
using namespace fe2dem::micro::testing;

namespace
{
  template <int dim>
  int at(int a, int b, int e, int f)
  {
    return ((a * dim + b) * dim + e) * dim + f;
  }
} // namespace

TEST(NetworkTangent, TheHexagonalLatticeGivesTheClosedFormWithItsPrestress)
{
  // The closed forms of LatticeElasticity.TheAnswerOfADampedLatticeIsItsStressAtRest (derived there from
  // the Love-Weber stress at F = I + eps): the lattice moves affinely, so relaxed = locked.
  const double r = 1e-3, L = 2 * r * (1 - 1e-3), kn = 1e6, kt = 0.5e6, t = 2e-3, f0 = kn * (2 * r - L);
  const double c11 = (9 * kn + 3 * kt - 3 * f0 / L) / (4 * std::sqrt(3.0) * t);
  const double c12 = 3 * (kn - kt + 5 * f0 / L) / (4 * std::sqrt(3.0) * t);
  const double two_c66 = 3 * (kn + kt - 3 * f0 / L) / (2 * std::sqrt(3.0) * t);
  const auto   p = hexagonal_8(r, L);
  LinearSpringDashpot::Parameters law;
  law.kn = kn, law.kt = kt, law.friction = 0.5;
  DemSystem<2, LinearSpringDashpot> lattice(p.cell, p.x, p.radius, law, integration(1e-6, t));
  const auto nt = network_tangent(lattice);
  ASSERT_TRUE(nt.ok) << nt.failure;
  EXPECT_EQ(nt.n_contacts, 24u);
  EXPECT_EQ(nt.n_sliding, 0u);
  for (const auto *tangent : {&nt.relaxed, &nt.locked})
    {
      const auto C = strain_tangent<2>(*tangent, Mat<2>::Identity());
      EXPECT_NEAR(C[at<2>(0, 0, 0, 0)], c11, 1e-9 * c11);
      EXPECT_NEAR(C[at<2>(1, 1, 1, 1)], c11, 1e-9 * c11);
      EXPECT_NEAR(C[at<2>(0, 0, 1, 1)], c12, 1e-9 * c11);
      EXPECT_NEAR(C[at<2>(1, 1, 0, 0)], c12, 1e-9 * c11);
      EXPECT_NEAR(2 * C[at<2>(0, 1, 0, 1)], two_c66, 1e-9 * c11);
      EXPECT_NEAR(C[at<2>(0, 0, 0, 1)], 0.0, 1e-9 * c11);
    }
}

namespace
{
  /// Largest difference between the relaxed (and the locked) network tangent and central differences of
  /// the RVE's relaxed answers to +-h of each symmetric strain component, relative to the largest modulus.
  template <int dim>
  std::pair<double, double> relaxed_against_probes(DemSystem<dim, LinearSpringDashpot> system, double h,
                                                   NetworkTangent<dim> &nt)
  {
    relax(system, 1e-10, 400000);
    system.zero_velocities();
    nt = network_tangent(system);
    EXPECT_TRUE(nt.ok) << nt.failure;
    const auto   C = strain_tangent<dim>(nt.relaxed, system.cell().deformation());
    const auto   C_locked = strain_tangent<dim>(nt.locked, system.cell().deformation());
    RveParameters rp;
    rp.loading_steps = 200, rp.unbalanced_tolerance = 1e-10, rp.kinetic_ratio_tolerance = 1e-16;
    rp.max_relaxation_steps = 400000;
    const Rve<dim, LinearSpringDashpot> rve(system, rp);
    double largest = 0.0, worst = 0.0, worst_locked = 0.0;
    for (int k = 0; k < dim * dim; ++k)
      largest = std::max(largest, std::abs(C[k * (dim * dim) + k]));
    for (int g = 0; g < dim; ++g)
      for (int e = g; e < dim; ++e)
        {
          Mat<dim> strain = Mat<dim>::Zero();
          strain(g, e) = strain(e, g) = h;
          const auto plus = rve.probe(strain), minus = rve.probe(-strain);
          EXPECT_EQ(plus.status, RveStatus::converged) << plus.message;
          EXPECT_EQ(minus.status, RveStatus::converged) << minus.message;
          for (int a = 0; a < dim; ++a)
            for (int b = 0; b < dim; ++b)
              {
                const double probed = (plus.stress(a, b) - minus.stress(a, b)) / (2 * h);
                const double factor = g == e ? 1.0 : 2.0;
                worst = std::max(worst, std::abs(probed - factor * C[at<dim>(a, b, g, e)]));
                worst_locked = std::max(worst_locked, std::abs(probed - factor * C_locked[at<dim>(a, b, g, e)]));
              }
        }
    std::printf("network tangent against central differences (h = %g), of the largest modulus: relaxed %.3g, "
                "locked %.3g\n", h, worst / largest, worst_locked / largest);
    return {worst / largest, worst_locked / largest};
  }
} // namespace

TEST(NetworkTangent, ARandomPackingWithoutSlidingGivesTheProbedTangent2D)
{
  // Friction high enough that no contact slides within the probe: the relaxed answer is the linear
  // response of the network, which the condensation gives (paper eq. 42)
  auto system = dense_packing<2>(60, 1e5, 10.0, 7);
  NetworkTangent<2> nt;
  const auto [relaxed, locked] = relaxed_against_probes<2>(system, 1e-6, nt);
  EXPECT_EQ(nt.n_sliding, 0u);
  EXPECT_GT(nt.n_free, 0u); // rattlers, left out
  EXPECT_LT(relaxed, 1e-6);
  EXPECT_GT(locked, 0.1); // the particles' relaxation is most of the answer
}

TEST(NetworkTangent, ARandomPackingWithoutSlidingGivesTheProbedTangent3D)
{
  auto system = dense_packing<3>(60, 1e5, 10.0, 11);
  NetworkTangent<3> nt;
  const auto [relaxed, locked] = relaxed_against_probes<3>(system, 1e-6, nt);
  EXPECT_EQ(nt.n_sliding, 0u);
  EXPECT_LT(relaxed, 1e-6);
  EXPECT_GT(locked, 0.1);
}

namespace
{
  RveParameters tight_rve()
  {
    RveParameters rp;
    rp.loading_steps = 200, rp.unbalanced_tolerance = 1e-10, rp.kinetic_ratio_tolerance = 1e-16;
    rp.max_relaxation_steps = 400000;
    return rp;
  }

  /// The pre-stressed hexagonal lattice (k_n = 1e6, k_t = 0.5e6 N/m, mu = 0.02) as an RVE, compressed by
  /// 2e-4 along x and committed there: its 60 and 120 degree contacts at their Coulomb limit.
  Rve<2, LinearSpringDashpot> compressed_sliding_lattice()
  {
    const double r = 1e-3, L = 2 * r * (1 - 1e-3), t = 2e-3;
    const auto   p = hexagonal_8(r, L);
    LinearSpringDashpot::Parameters law;
    law.kn = 1e6, law.kt = 0.5e6, law.friction = 0.02;
    DemSystem<2, LinearSpringDashpot> lattice(p.cell, p.x, p.radius, law, integration(1e-6, t));
    Rve<2, LinearSpringDashpot>       rve(lattice, tight_rve());
    Mat<2>                            strain = Mat<2>::Zero();
    strain(0, 0)                             = -2e-4;
    const auto loaded                        = rve.apply_strain(strain);
    EXPECT_EQ(loaded.status, RveStatus::converged) << loaded.message;
    rve.commit();
    return rve;
  }
} // namespace

TEST(NetworkTangent, ASlidingLatticeGivesTheForwardProbeOfItsLoadingDirection)
{
  // The pre-stressed hexagonal lattice compressed along x with little friction: its 60 and 120 degree
  // contacts reach the Coulomb limit and slide (the torques of a disk's contacts still cancel, so it
  // moves affinely). A further compression keeps them sliding: the Coulomb-consistent tangent is the
  // forward difference along that direction, and differs from the tangent of sticking contacts.
  const double r = 1e-3, L = 2 * r * (1 - 1e-3), t = 2e-3;
  const auto   p   = hexagonal_8(r, L);
  const auto   rve = compressed_sliding_lattice();
  Mat<2>       strain = rve.committed_strain();
  DemSystem<2, LinearSpringDashpot> state = rve.committed();
  auto                              law   = state.law_parameters();
  const auto nt = network_tangent(state);
  ASSERT_TRUE(nt.ok) << nt.failure;
  EXPECT_EQ(nt.n_sliding, 16u);
  const auto C = strain_tangent<2>(nt.relaxed, state.cell().deformation());
  const double h = 1e-8;
  Mat<2> further = strain;
  further(0, 0) -= h;
  const auto sigma0 = state.stress(), sigma1 = rve.probe(further).stress;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      EXPECT_NEAR(-(sigma1(a, b) - sigma0(a, b)) / h, C[at<2>(a, b, 0, 0)], 1e-6 * C[0]) << a << b;
  // sticking contacts: the same lattice with enough friction is stiffer along x by the k_t terms
  law.friction = 10;
  DemSystem<2, LinearSpringDashpot> sticking(p.cell, p.x, p.radius, law, integration(1e-6, t));
  const auto C_sticking = strain_tangent<2>(network_tangent(sticking).relaxed, Mat<2>::Identity());
  EXPECT_GT(C_sticking[0] - C[0], 0.1 * C[0]);
}

namespace
{
  /// sigma + d sigma / dE : dE of the network (its stress at rest plus the linear response)
  template <int dim>
  Mat<dim> linear_answer(const ElasticNetwork<dim> &network, const Mat<dim> &stress, const Mat<dim> &dE)
  {
    Mat<dim> sigma = stress;
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b)
        for (int e = 0; e < dim; ++e)
          for (int f = 0; f < dim; ++f)
            sigma(a, b) += network.tangent.relaxed[at<dim>(a, b, e, f)] * dE(e, f);
    return sigma;
  }
} // namespace

TEST(ElasticNetwork, ASmallIncrementIsElasticAndAnsweredByTheNetwork)
{
  // A random packing at rest (mu = 0.5, compacted frictionless: no contact near its Coulomb limit): a
  // 1e-6 increment keeps every contact elastic, and the network's linear answer is the DEM answer; a
  // 1e-2 shear does not, and the bound says so before the DEM shows it.
  auto system = dense_packing<2>(60, 1e5, 0.5, 7);
  relax(system, 1e-10, 400000);
  system.zero_velocities();
  const Rve<2, LinearSpringDashpot> rve(system, tight_rve());
  DemSystem<2, LinearSpringDashpot> copy    = rve.committed();
  const auto                        network = elastic_network(copy);
  ASSERT_TRUE(network.tangent.ok) << network.tangent.failure;
  EXPECT_GT(network.gaps.size(), 0u);
  Mat<2> strain;
  strain << -1e-6, 0.4e-6, 0.4e-6, 0.3e-6;
  EXPECT_EQ(elastic_violation<2>(network, strain, 0.1), "");
  const Mat<2> sigma0 = rve.committed().stress();
  const Mat<2> dem    = rve.probe(strain).stress;
  const Mat<2> linear = linear_answer<2>(network, sigma0, strain); // F = I: dE = d eps
  std::printf("elastic increment: |DEM - network| / |DEM - sigma0| = %.3g\n", (dem - linear).norm() / (dem - sigma0).norm());
  EXPECT_LT((dem - linear).norm(), 1e-4 * (dem - sigma0).norm());
  Mat<2> shear;
  shear << 0, 1e-2, 1e-2, 0;
  const std::string why = elastic_violation<2>(network, shear, 0.1);
  EXPECT_NE(why, "");
  std::printf("1e-2 shear: %s\n", why.c_str());
}

TEST(ElasticNetwork, ASlidingLatticeUnloadsElasticallyAndSlidesOnLoading)
{
  // The sliding lattice of the test above (16 of 24 contacts at the Coulomb limit after a compression
  // along x): compressing further slides them (not elastic); unloading a little makes them stick, and
  // the answer is the sticking network's, stiffer than the sliding one (what a quiet point past a peak
  // does).
  const auto   rve    = compressed_sliding_lattice();
  const Mat<2> strain = rve.committed_strain();
  DemSystem<2, LinearSpringDashpot> state   = rve.committed();
  const auto                        network = elastic_network(state);
  ASSERT_TRUE(network.tangent.ok) << network.tangent.failure;
  EXPECT_EQ(network.tangent.n_sliding, 16u); // at the limit, linearized as sticking
  const Mat<2> F = rve.committed().cell().deformation();
  Mat<2>       step = Mat<2>::Zero();
  step(0, 0)        = -1e-6;
  const std::string loading = elastic_violation<2>(network, Mat<2>(step * F.inverse()), 0.1);
  EXPECT_NE(loading.find("Coulomb"), std::string::npos) << loading;
  step(0, 0) = 1e-6; // unloading: the contacts at their limit move inside it
  const Mat<2> dE = step * F.inverse();
  EXPECT_EQ(elastic_violation<2>(network, dE, 0.1), "");
  const Mat<2> sigma0 = rve.committed().stress();
  const Mat<2> dem    = rve.probe(Mat<2>(strain + step)).stress;
  const Mat<2> linear = linear_answer<2>(network, sigma0, dE);
  std::printf("unloading: |DEM - network| / |DEM - sigma0| = %.3g\n", (dem - linear).norm() / (dem - sigma0).norm());
  EXPECT_LT((dem - linear).norm(), 1e-4 * (dem - sigma0).norm());
  // the sliding network's answer to the same unloading is off by its softness
  DemSystem<2, LinearSpringDashpot> again   = rve.committed();
  const auto                        sliding = network_tangent(again);
  ElasticNetwork<2>                 soft    = network;
  soft.tangent                              = sliding;
  EXPECT_GT((dem - linear_answer<2>(soft, sigma0, dE)).norm(), 0.05 * (dem - sigma0).norm());
}

namespace
{
  /// A fast drive (5 steps, a quarter of a contact's period) of a packing without sliding under an elastic
  /// increment, with and without the network predictor, against the quasi-static answer (2000 steps).
  template <int dim>
  void predictor_lands_on_the_linear_response(std::uint64_t seed)
  {
    auto system = dense_packing<dim>(60, 1e5, 10.0, seed);
    relax(system, 1e-10, 400000);
    system.zero_velocities();
    Mat<dim> strain = Mat<dim>::Zero();
    strain(0, 0)    = -1e-6;
    strain(1, 1)    = 0.3e-6;
    strain(0, 1) = strain(1, 0) = 0.4e-6;
    auto answer = [&](bool predictor, unsigned long relaxation_cap, unsigned long steps) {
      RveParameters rp        = tight_rve();
      rp.loading_steps        = steps;
      rp.network_predictor    = predictor;
      rp.max_relaxation_steps = relaxation_cap;
      const Rve<dim, LinearSpringDashpot> rve(system, rp);
      return rve.probe(strain);
    };
    const auto     slow   = answer(false, 400000, 2000);
    const auto     guided = answer(true, 400000, 5), plain = answer(false, 400000, 5);
    const auto     landed = answer(true, 0, 5), thrown = answer(false, 0, 5);
    const double   change = (slow.stress - system.stress()).norm();
    auto           off    = [&](const RveResponse<dim> &r) { return (r.stress - slow.stress).norm() / change; };
    std::printf("%dD predictor: at the end of a 5-step drive off the quasi-static answer by %.3g of its change "
                "(without: %.3g), relaxed %.3g (without: %.3g); relaxation %lu steps (without: %lu)\n", dim,
                off(landed), off(thrown), off(guided), off(plain), guided.steps - 5, plain.steps - 5);
    ASSERT_EQ(slow.status, RveStatus::converged) << slow.message;
    ASSERT_EQ(guided.status, RveStatus::converged) << guided.message;
    EXPECT_LT(off(landed), 0.03);
    EXPECT_GT(off(thrown), 2.5 * off(landed)); // the affine drive leaves the particles' relaxation to do
    EXPECT_LT(off(guided), 0.03);
    EXPECT_LT(guided.steps, plain.steps);
  }
} // namespace

TEST(NetworkPredictor, AFastDriveLandsOnTheLinearResponse2D)
{
  // The particles started on the network's predicted non-affine motion (Rve network_predictor) end a
  // fast drive near the quasi-static answer, and relax in fewer steps. What the relaxation leaves (1.5 %
  // of the change, with friction 10 or 1e6 alike, none at 2000 steps) is the fast drive's own.
  predictor_lands_on_the_linear_response<2>(7);
}

TEST(NetworkPredictor, AFastDriveLandsOnTheLinearResponse3D)
{
  predictor_lands_on_the_linear_response<3>(11);
}
