// The Rve value type: answers a strain from its committed state, deterministically; commit and
// rollback; failures reported, never averaged in.
#include "test_helpers.h"

#include <fe2dem/micro/rve.h>

#include <gtest/gtest.h>

using namespace fe2dem::micro;
using namespace fe2dem::micro::testing;

TEST(Rve, SimpleCubicLatticeUnderUniaxialStrainByHand)
{
  // 8 spheres on a simple cubic lattice (spacing a = 2r - delta), frictionless: stretching x by eps
  // changes the x contacts only, sigma_xx = -k_n (delta - a eps) / a^2 and sigma_yy = -k_n delta /
  // (a^2 (1 + eps)) (the volume grows); the lattice stays in equilibrium, so relaxation is immediate.
  const double r = 1e-3, delta = 2e-5, a = 2 * r - delta, kn = 1e5, eps = -1e-4;
  Packing<3>   p;
  p.cell = PeriodicCell<3>(2.0 * a * Mat<3>::Identity());
  for (int c = 0; c < 8; ++c)
    {
      p.x.push_back(Vec<3>(((c & 1) + 0.5) * a, (((c >> 1) & 1) + 0.5) * a, (((c >> 2) & 1) + 0.5) * a));
      p.radius.push_back(r);
    }
  LinearSpringDashpot::Parameters law;
  law.kn = kn, law.friction = 0.0;
  DemSystem<3, LinearSpringDashpot> system(p.cell, p.x, p.radius, law, integration(1e-6));
  Rve<3, LinearSpringDashpot>       rve(system, RveParameters{});
  Mat<3>                            strain = Mat<3>::Zero();
  strain(0, 0)                             = eps;
  const auto response                      = rve.apply_strain(strain);
  ASSERT_EQ(response.status, RveStatus::converged) << response.message;
  EXPECT_NEAR(response.stress(0, 0), -kn * (delta - a * eps) / (a * a), 1e-9 * kn * delta / (a * a));
  EXPECT_NEAR(response.stress(1, 1), -kn * delta / (a * a * (1 + eps)), 1e-9 * kn * delta / (a * a));
  EXPECT_EQ(response.steps, RveParameters{}.loading_steps); // no relaxation needed
}

TEST(Rve, SameTrialTwiceGivesTheSameAnswerAndCommitMovesOn)
{
  auto                        packing = dense_packing<2>(200, 1e5, 0.5, 51);
  Rve<2, LinearSpringDashpot> rve(packing, RveParameters{});
  Mat<2>                      strain;
  strain << -2e-3, 1e-3, 1e-3, 1e-3;
  const auto first = rve.apply_strain(strain);
  ASSERT_NE(first.status, RveStatus::failed) << first.message;
  rve.rollback();
  const auto again = rve.apply_strain(strain);
  EXPECT_EQ(again.stress, first.stress); // bitwise: a deterministic function of state and input
  EXPECT_EQ(again.steps, first.steps);
  rve.commit();
  EXPECT_LT((rve.committed_strain() - strain).norm(), 1e-15);
  // a further increment starts from the committed state
  const auto next = rve.apply_strain(2.0 * strain);
  ASSERT_NE(next.status, RveStatus::failed) << next.message;
  EXPECT_LT(next.stress(0, 0), first.stress(0, 0)); // more axial compression, more axial stress
  EXPECT_LT(first.stress(0, 0), packing.stress()(0, 0)); // compressed along x: more compressive than prepared
}

TEST(Rve, AFailedTrialIsReportedAndCannotBeCommitted)
{
  auto                        packing = dense_packing<2>(30, 1e5, 0.5, 52);
  Rve<2, LinearSpringDashpot> rve(packing, RveParameters{});
  Mat<2>                      strain;
  strain << 0.0, 3.0, 3.0, 0.0; // shears a 30-disk cell far beyond its perpendicular width
  const auto response = rve.apply_strain(strain);
  EXPECT_EQ(response.status, RveStatus::failed);
  EXPECT_NE(response.message.find("too thin"), std::string::npos) << response.message;
  EXPECT_TRUE(response.stress.allFinite());
  EXPECT_THROW(rve.commit(), SimulationError);
  rve.rollback();
  EXPECT_EQ(rve.committed_strain().norm(), 0.0);
}
