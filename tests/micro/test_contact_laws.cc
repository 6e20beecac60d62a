// Contact laws against analytic results, on the real engine (two-body impacts) and the law itself
// (stick/slip, where the geometry is prescribed).
#include "test_helpers.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace fe2dem::micro;
using namespace fe2dem::micro::testing;

namespace
{
  /// Runs a head-on impact of two equal particles (speed v0 each, towards each other) and returns
  /// {contact duration, coefficient of restitution}.
  template <int dim, class Law>
  std::pair<double, double> impact(const typename Law::Parameters &law, double r, double v0, double dt)
  {
    Packing<dim>          p  = pair<dim>(r, 2.0 * r + 4.0 * v0 * dt); // contact after ~2 steps
    IntegrationParameters ip = integration(dt, 2e-3);
    DemSystem<dim, Law>   s(p.cell, p.x, p.radius, law, ip);
    const std::size_t     a = s.index_of(0), b = s.index_of(1);
    s.particles().v[a][0] = v0, s.particles().v[b][0] = -v0;
    const Mat<dim> H = s.cell().matrix();
    long           first = -1, last = -1;
    for (long k = 0; k < 2000000 && (first < 0 || last < 0 || k < last + 10); ++k)
      {
        s.compute_forces();
        if (s.n_touching() > 0)
          {
            if (first < 0)
              first = k;
            last = k;
          }
        s.advance(H);
      }
    // contact begins where the overlap crosses zero between steps; linear interpolation of the gap
    // is not needed at dt = t_c / 2000, the count of touching steps is exact to one step
    const double duration = (last - first + 1) * dt;
    const double v_out    = s.particles().v[b][0] - s.particles().v[a][0];
    return {duration, v_out / (2.0 * v0)};
  }
} // namespace

TEST(LinearSpringDashpot, NormalImpactRestitutionAndDuration3D)
{
  // Analytic for the unclipped linear spring-dashpot (Schwager & Pöschel 2008):
  //   e = exp(-pi beta / sqrt(1 - beta^2)), t_c = pi / (omega_0 sqrt(1 - beta^2)), omega_0 = sqrt(k_n / m*).
  LinearSpringDashpot::Parameters law;
  law.kn = 1e5, law.damping_ratio = 0.3, law.friction = 0.0;
  const double r = 1e-3, m = 2650.0 * 4.0 / 3.0 * M_PI * r * r * r, m_eff = 0.5 * m;
  const double omega0 = std::sqrt(law.kn / m_eff), root = std::sqrt(1.0 - 0.09);
  const double t_c = M_PI / (omega0 * root), e = std::exp(-M_PI * 0.3 / root);
  const auto [duration, restitution] = impact<3, LinearSpringDashpot>(law, r, 0.1, t_c / 2000.0);
  EXPECT_NEAR(duration / t_c, 1.0, 1.5e-3); // one step in 2000, either end
  EXPECT_NEAR(restitution, e, 2e-3 * e);
}

TEST(LinearSpringDashpot, ElasticImpactIsPerfectlyElastic2D)
{
  // beta = 0: e = 1 and t_c = pi sqrt(m*/k_n) (half a period of the contact oscillator)
  LinearSpringDashpot::Parameters law;
  law.kn = 1e5, law.friction = 0.0;
  const double r = 1e-3, m = 2650.0 * M_PI * r * r * 2e-3, m_eff = 0.5 * m;
  const double t_c = M_PI * std::sqrt(m_eff / law.kn);
  const auto [duration, restitution] = impact<2, LinearSpringDashpot>(law, r, 0.05, t_c / 2000.0);
  EXPECT_NEAR(duration / t_c, 1.0, 1.5e-3);
  EXPECT_NEAR(restitution, 1.0, 1e-5); // leapfrog is symplectic: no energy lost in an elastic collision
}

TEST(HertzMindlin, ElasticImpactDurationMatchesHertzTheory)
{
  // Hertz impact of two identical elastic spheres (Johnson, Contact Mechanics, 1985, eq. 11.24):
  //   t_c = 2.868 (m*^2 / (R* E*^2 v_rel))^{1/5}, with v_rel the approach speed, e = 1.
  HertzMindlin::Parameters law;
  law.youngs_modulus = 1e8, law.poisson_ratio = 0.3, law.friction = 0.0;
  const double r = 1e-3, m = 2650.0 * 4.0 / 3.0 * M_PI * r * r * r, m_eff = 0.5 * m, r_eff = 0.5 * r;
  const double v0 = 0.1, e_star = law.effective_modulus();
  const double t_c = 2.868 * std::pow(m_eff * m_eff / (r_eff * e_star * e_star * 2.0 * v0), 0.2);
  const auto [duration, restitution] = impact<3, HertzMindlin>(law, r, v0, t_c / 4000.0);
  EXPECT_NEAR(duration / t_c, 1.0, 2e-3); // the constant 2.868 is given to 4 digits
  EXPECT_NEAR(restitution, 1.0, 1e-4);
}

TEST(HertzMindlin, StaticForceAndStiffnesses)
{
  // f_n = 4/3 E* sqrt(R*) delta^{3/2}, k_t = 8 G* sqrt(R* delta) (Di Renzo & Di Maio 2004)
  HertzMindlin::Parameters law;
  law.youngs_modulus = 7e10, law.poisson_ratio = 0.25, law.friction = 0.5;
  ContactGeometry<3> g;
  g.n = Vec<3>(1, 0, 0), g.overlap = 1e-6, g.v_rel = Vec<3>(0, 1e-3, 0), g.r_eff = 5e-4, g.m_eff = 1e-5;
  g.omega_i = g.omega_j = Vec<3>::Zero();
  HertzMindlin::History<3> h{Vec<3>::Zero()};
  Vec<3>                   moment = Vec<3>::Zero();
  using F       = Features<true, false, false, false>;
  const double dt = 1e-9;
  const auto   out = HertzMindlin::compute<3, F>(g, law, h, moment, dt, nullptr);
  const double e_star = 7e10 / (2.0 * (1.0 - 0.0625));
  const double g_star = 7e10 / (4.0 * 1.75 * 1.25);
  EXPECT_NEAR(out.fn, 4.0 / 3.0 * e_star * std::sqrt(5e-4) * std::pow(1e-6, 1.5), 1e-12 * out.fn);
  EXPECT_NEAR(out.f[1], -8.0 * g_star * std::sqrt(5e-4 * 1e-6) * 1e-3 * dt, 1e-9 * std::abs(out.f[1]));
}

TEST(LinearSpringDashpot, StickThenSlipAtTheCoulombLimit)
{
  // Constant overlap, constant tangential sliding speed: |f_t| = k_t v t while k_t v t < mu k_n delta
  // (stick), then |f_t| = mu k_n delta (slip), dissipating mu f_n per unit slip (paper eqs. 46-47).
  LinearSpringDashpot::Parameters law;
  law.kn = 1e5, law.kt = 4e4, law.friction = 0.4;
  ContactGeometry<3> g;
  const double v = 2.1e-3; // limit / (k_t v dt) is not an integer: no step ends exactly at the limit
  g.n = Vec<3>(0, 0, 1), g.overlap = 1e-5, g.v_rel = Vec<3>(v, 0, 0), g.r_eff = 5e-4, g.m_eff = 1e-5;
  g.omega_i = g.omega_j = Vec<3>::Zero();
  LinearSpringDashpot::History<3> h{Vec<3>::Zero()};
  Vec<3>                          moment = Vec<3>::Zero();
  using F                 = Features<true, false, true, false>;
  const double dt         = 1e-5;
  const double limit      = law.friction * law.kn * g.overlap; // 0.4 N
  const int    stick_steps = static_cast<int>(std::floor(limit / (law.kt * v * dt)));
  ContactDissipation diss;
  for (int k = 1; k <= stick_steps; ++k)
    {
      const auto out = LinearSpringDashpot::compute<3, F>(g, law, h, moment, dt, &diss);
      ASSERT_FALSE(out.sliding) << "step " << k;
      EXPECT_NEAR(out.f[0], -law.kt * v * dt * k, 1e-12);
    }
  EXPECT_EQ(diss.friction, 0.0);
  const int slip_steps = 100;
  for (int k = 0; k < slip_steps; ++k)
    {
      const auto out = LinearSpringDashpot::compute<3, F>(g, law, h, moment, dt, &diss);
      EXPECT_TRUE(out.sliding);
      EXPECT_NEAR(out.f[0], -limit, 1e-12);
      EXPECT_NEAR(out.f[2], law.kn * g.overlap, 1e-12);
    }
  // slip = total tangential travel - elastic stretch of the spring at the limit; dissipation = limit * slip
  const double slip = v * dt * (stick_steps + slip_steps) - limit / law.kt;
  EXPECT_NEAR(diss.friction, limit * slip, 1e-9 * limit * slip);
}

TEST(LinearSpringDashpot, TangentialSpringFollowsARotatingContactPlane)
{
  // Carrying the history with a rotating normal keeps its magnitude and keeps it in the plane.
  Vec<3> h(1.0, 0.0, 0.0);
  Vec<3> n(0.0, 0.0, 1.0);
  const double angle = 1e-3;
  for (int k = 0; k < 1000; ++k)
    {
      const double a = angle * (k + 1);
      n              = Vec<3>(std::sin(a), 0.0, std::cos(a));
      tangent::rotate_with_contact(h, n, Vec<3>::Zero(), Vec<3>::Zero(), 1.0);
    }
  EXPECT_NEAR(h.norm(), 1.0, 1e-12);
  EXPECT_NEAR(h.dot(n), 0.0, 1e-12);
  EXPECT_NEAR(h[0], std::cos(1.0), 1e-3); // the minimal rotation to first order per step
}

TEST(RollingResistance, MomentIsCappedAtMuRTimesNormalForce)
{
  LinearSpringDashpot::Parameters law;
  law.kn = 1e5, law.kt = 5e4, law.friction = 0.5, law.rolling.mu_r = 0.1;
  ContactGeometry<3> g;
  g.n = Vec<3>(1, 0, 0), g.overlap = 1e-5, g.v_rel = Vec<3>::Zero(), g.r_eff = 5e-4, g.m_eff = 1e-5;
  law.rolling.stiffness = 1.0; // N m/rad: the cap is reached after 25 steps
  g.omega_i = Vec<3>(0, 0, 1.0), g.omega_j = Vec<3>(0, 0, -1.0);
  LinearSpringDashpot::History<3> h{Vec<3>::Zero()};
  Vec<3>                          moment = Vec<3>::Zero();
  using F = Features<true, true, true, false>;
  ContactDissipation diss;
  ContactForce<3>    out;
  for (int k = 0; k < 2000; ++k)
    out = LinearSpringDashpot::compute<3, F>(g, law, h, moment, 1e-6, &diss);
  const double limit = 0.1 * 5e-4 * law.kn * 1e-5;
  EXPECT_NEAR(out.couple.norm(), limit, 1e-15);
  EXPECT_GT(out.couple[2], 0.0); // opposes omega_j - omega_i = -2 e_z
  EXPECT_GT(diss.rolling, 0.0);
}

TEST(RollingResistance, AStiffnessThatUnderflowsHoldsNoEnergy)
{
  // mu_r = 1e-300 switches rolling resistance on, and k_r = 2.25 k_n mu_r^2 R*^2 underflows to 0: the moment
  // stays 0 and so does its energy (issue 28: 0/0 made the elastic energy NaN and no preparation converged)
  LinearSpringDashpot::Parameters law;
  law.kn = 1e5, law.kt = 5e4, law.friction = 0.5, law.rolling.mu_r = 1e-300;
  ASSERT_TRUE(LinearSpringDashpot::has_rolling(law));
  ASSERT_EQ(law.rolling.k_r(law.kn, 5e-4), 0.0);
  const LinearSpringDashpot::History<2> h{1e-3};
  EXPECT_EQ(LinearSpringDashpot::elastic_energy<2>(law, h, 0.0, 1e-5, 5e-4), 0.5 * 1e5 * 1e-10 + 0.5 * 1e-6 / 5e4);
}

TEST(ContactLaws, RegistryFindsLawsByNameAndRejectsOthers)
{
  EXPECT_EQ(with_contact_law("linear", [](auto law) { return std::string(decltype(law)::name); }), "linear");
  EXPECT_EQ(with_contact_law("hertz mindlin", [](auto law) { return std::string(decltype(law)::name); }),
            "hertz mindlin");
  try
    {
      with_contact_law("hooke", [](auto) { return 0; });
      FAIL() << "no error for an unknown law";
    }
  catch (const InputError &e)
    {
      EXPECT_NE(std::string(e.what()).find("hooke"), std::string::npos);
      EXPECT_NE(std::string(e.what()).find("linear|hertz mindlin"), std::string::npos);
    }
}

TEST(ContactLaws, NegativeStiffnessIsRejectedByName)
{
  LinearSpringDashpot::Parameters law;
  law.kn = -1.0;
  try
    {
      validate_law_parameters<LinearSpringDashpot>(law);
      FAIL();
    }
  catch (const InputError &e)
    {
      EXPECT_NE(std::string(e.what()).find("normal stiffness"), std::string::npos) << e.what();
    }
}
