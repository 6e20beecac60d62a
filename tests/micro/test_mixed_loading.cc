// Mixed strain/stress control: the servo reaches its target within 1 % and holds it.
#include "test_helpers.h"

#include <fe2dem/micro/mixed_loading.h>

#include <gtest/gtest.h>

using namespace fe2dem::micro;
using namespace fe2dem::micro::testing;

namespace
{
  /// Runs n steps under the loading; returns the mean stress over the last window steps and the largest
  /// relative deviation of the controlled normal stresses from their targets over that window.
  template <int dim>
  std::pair<Mat<dim>, double> run(DemSystem<dim, LinearSpringDashpot> &s, const MixedLoading<dim> &m, int n, int window)
  {
    ServoState<dim> servo;
    Mat<dim>        mean = Mat<dim>::Zero();
    double   worst = 0.0;
    for (int k = 0; k < n; ++k)
      {
        const Mat<dim> H = mixed_control_step(s, m, servo);
        if (k >= n - window)
          {
            mean += s.stress() / window;
            for (int a = 0; a < dim; ++a)
              if (m.stress_controlled(a, a))
                worst = std::max(worst, std::abs(s.stress()(a, a) / m.target_stress(a, a) - 1.0));
          }
        s.advance(H);
      }
    return {mean, worst};
  }
} // namespace

TEST(MixedLoading, IsotropicServoReachesAndHoldsTheTargetPressure)
{
  // from a packing prepared at 100 kPa to 200 kPa, frictional, with local damping
  auto s = dense_packing<3>(300, 1e5, 0.5, 41, false, 0.2);
  const auto [mean, worst] = run(s, MixedLoading<3>::isotropic(2e5), 12000, 3000);
  EXPECT_NEAR(-mean.trace() / 3, 2e5, 0.01 * 2e5);
  EXPECT_LT(worst, 0.02) << "held within 2 % at every step of the last 3000";
}

TEST(MixedLoading, DrainedTriaxialKeepsTheConfiningStress3D)
{
  auto         s  = dense_packing<3>(300, 1e5, 0.5, 42, false, 0.2);
  const Mat<3> H0 = s.cell().matrix();
  const auto [mean, worst] = run(s, MixedLoading<3>::triaxial(-0.2, 1e5), 12000, 4000);
  EXPECT_NEAR(mean(1, 1), -1e5, 0.01 * 1e5);
  EXPECT_NEAR(mean(2, 2), -1e5, 0.01 * 1e5);
  EXPECT_LT(mean(0, 0), 1.2 * mean(1, 1)) << "axial stress rises above the confinement";
  // the strain-controlled components: axial strain as prescribed, no shear
  const Mat<3> F = s.cell().matrix() * H0.inverse();
  EXPECT_NEAR(F(0, 0), std::pow(1.0 - 0.2 * s.time_step(), 12000), 2e-12); // 12000 products of (1 + eps_dot dt)
  EXPECT_EQ(F(0, 1), 0.0);
  EXPECT_EQ(F(1, 2), 0.0);
}

TEST(MixedLoading, BiaxialPlaneStrainKeepsTheLateralStress2D)
{
  auto s = dense_packing<2>(300, 1e5, 0.5, 43, false, 0.2);
  const auto [mean, worst] = run(s, MixedLoading<2>::triaxial(-0.2, 1e5), 12000, 4000);
  EXPECT_NEAR(mean(1, 1), -1e5, 0.01 * 1e5);
  EXPECT_LT(mean(0, 0), 1.2 * mean(1, 1));
}

TEST(MixedLoading, AnAsymmetricMaskIsRejected)
{
  MixedLoading<3> m;
  m.stress_controlled(0, 1) = true;
  EXPECT_THROW(m.validate(), InputError);
}
