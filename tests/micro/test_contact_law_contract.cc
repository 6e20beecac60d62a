// What every law of the registry (micro/contact_laws.h) must satisfy, whatever its formulas: a typed
// test over ContactLaws, so that a new law is checked by adding its row. Geometry is prescribed (the law
// alone); the expected values come from the law's own declared stiffness and energy.
#include <fe2dem/micro/contact_laws.h>

#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

using namespace fe2dem::micro;

namespace
{
  template <class Tuple>
  struct AsGTestTypes;
  template <class... Laws>
  struct AsGTestTypes<std::tuple<Laws...>>
  {
    using type = ::testing::Types<Laws...>;
  };

  constexpr double r_eff = 5e-4, m_eff = 1e-5, overlap0 = 1e-6, pi = 3.14159265358979323846;

  template <int dim>
  ContactGeometry<dim> geometry(double overlap, const Vec<dim> &n, const Vec<dim> &v_rel)
  {
    ContactGeometry<dim> g;
    g.n = n, g.overlap = overlap, g.v_rel = v_rel, g.r_eff = r_eff, g.m_eff = m_eff;
    g.omega_i = g.omega_j = RotationTraits<dim>::zero();
    return g;
  }

  template <int dim>
  Vec<dim> unit(int k)
  {
    return Vec<dim>::Unit(k);
  }

  template <class Law>
  typename Law::Parameters parameters(double friction, double damping)
  {
    typename Law::Parameters p; // the law's defaults
    p.friction = friction, p.damping_ratio = damping;
    return p;
  }

  /// The normal force of compute() at rest (no dashpot, no history).
  template <class Law, int dim>
  double resting_normal_force(const typename Law::Parameters &p, double overlap)
  {
    auto h = zero_history<typename Law::template History<dim>>();
    Rot<dim>                            moment = RotationTraits<dim>::zero();
    const auto g = geometry<dim>(overlap, unit<dim>(0), Vec<dim>::Zero());
    return Law::template compute<dim, Features<false, false, false, false>>(g, p, h, moment, 1e-7, nullptr).fn;
  }
} // namespace

template <class Law>
class ContactLawContract : public ::testing::Test
{};
TYPED_TEST_SUITE(ContactLawContract, typename AsGTestTypes<ContactLaws>::type);

TYPED_TEST(ContactLawContract, NormalForceIsElasticOnLoadingAndUnloading)
{
  // Without a dashpot f_n depends on the overlap alone: the same on loading and unloading, rising
  // monotonically from 0, as elastic_normal_force says; normal_stiffness is its derivative.
  using Law       = TypeParam;
  const auto p    = parameters<Law>(0.0, 0.0);
  const double dt = 1e-7, v = overlap0 / (200 * dt);
  auto h = zero_history<typename Law::template History<3>>();
  Vec<3>                            moment = Vec<3>::Zero();
  std::vector<double>               loading;
  double                            previous = 0.0;
  for (int k = 1; k <= 200; ++k) // approach at speed v: v_rel . n = -v
    {
      const auto g   = geometry<3>(k * v * dt, unit<3>(2), -v * unit<3>(2));
      const auto out = Law::template compute<3, Features<false, false, false, false>>(g, p, h, moment, dt, nullptr);
      EXPECT_GT(out.fn, previous) << "step " << k;
      EXPECT_NEAR(out.fn, Law::elastic_normal_force(p, r_eff, g.overlap), 1e-12 * out.fn);
      previous = out.fn;
      loading.push_back(out.fn);
    }
  for (int k = 199; k >= 1; --k) // separation at the same speed
    {
      const auto g   = geometry<3>(k * v * dt, unit<3>(2), v * unit<3>(2));
      const auto out = Law::template compute<3, Features<false, false, false, false>>(g, p, h, moment, dt, nullptr);
      EXPECT_DOUBLE_EQ(out.fn, loading[k - 1]) << "overlap " << k;
    }
  EXPECT_EQ(Law::elastic_normal_force(p, r_eff, 0.0), 0.0);
  for (double d : {0.3 * overlap0, overlap0, 3.0 * overlap0})
    {
      const double h_fd  = 1e-4 * d;
      const double slope = (Law::elastic_normal_force(p, r_eff, d + h_fd) - Law::elastic_normal_force(p, r_eff, d - h_fd)) /
                           (2.0 * h_fd);
      EXPECT_NEAR(Law::normal_stiffness(p, r_eff, d), slope, 1e-7 * slope) << "overlap " << d;
    }
}

TYPED_TEST(ContactLawContract, ReportsTheDashpotPartOfTheNormalForce)
{
  // fn = elastic_normal_force + fn_viscous: the stress at rest leaves fn_viscous out (micro/README,
  // "Homogenized outputs"). Approaching (v_rel . n < 0) the dashpot pushes apart, separating it pulls.
  using Law       = TypeParam;
  const double dt = 1e-7, v = 1e-3;
  for (const double beta : {0.0, 0.3})
    for (const double vn : {-v, 0.0, v})
      {
        const auto p = parameters<Law>(0.5, beta);
        auto       h = zero_history<typename Law::template History<3>>();
        Vec<3>     moment = Vec<3>::Zero();
        const auto g      = geometry<3>(overlap0, unit<3>(2), vn * unit<3>(2));
        const auto out    = Law::template compute<3, Features<true, false, false, false>>(g, p, h, moment, dt, nullptr);
        const double elastic = Law::elastic_normal_force(p, r_eff, overlap0);
        EXPECT_NEAR(out.fn - out.fn_viscous, elastic, 1e-12 * elastic) << "beta " << beta << ", v_n " << vn;
        if (beta == 0.0 || vn == 0.0)
          EXPECT_EQ(out.fn_viscous, 0.0) << "beta " << beta << ", v_n " << vn;
        else
          EXPECT_GT(-vn * out.fn_viscous, 0.0) << "beta " << beta << ", v_n " << vn;
      }
}

TYPED_TEST(ContactLawContract, NormalForceIsTheDerivativeOfTheStoredEnergy)
{
  using Law    = TypeParam;
  const auto p = parameters<Law>(0.5, 0.0);
  const auto h = zero_history<typename Law::template History<3>>();
  const Vec<3>                            moment = Vec<3>::Zero();
  EXPECT_EQ(Law::elastic_energy(p, h, moment, 0.0, r_eff), 0.0);
  for (double d : {0.3 * overlap0, overlap0, 3.0 * overlap0})
    {
      const double h_fd = 1e-4 * d;
      const double dE   = (Law::elastic_energy(p, h, moment, d + h_fd, r_eff) - Law::elastic_energy(p, h, moment, d - h_fd, r_eff)) /
                        (2.0 * h_fd);
      const double fn = resting_normal_force<Law, 3>(p, d);
      EXPECT_NEAR(dE, fn, 1e-7 * fn) << "overlap " << d;
    }
}

template <class Law, int dim>
void stick_then_slip()
{
  // Constant overlap, constant sliding speed: |f_t| grows by k_t v dt a step while below mu f_n, then
  // stays at mu f_n with the contact sliding (Coulomb), never above it.
  const auto   p  = parameters<Law>(0.3, 0.0);
  const double kt = Law::tangential_stiffness(p, r_eff, overlap0);
  const double fn = Law::elastic_normal_force(p, r_eff, overlap0);
  ASSERT_GT(kt, 0.0);
  const double dt = 1e-7, limit = p.friction * fn;
  const double v           = limit / (kt * dt * 100.5); // sticks for 100 steps
  const auto   g           = geometry<dim>(overlap0, unit<dim>(0), v * unit<dim>(1));
  auto h = zero_history<typename Law::template History<dim>>();
  Rot<dim>                            moment = RotationTraits<dim>::zero();
  for (int k = 1; k <= 300; ++k)
    {
      const auto   out = Law::template compute<dim, Features<true, false, false, false>>(g, p, h, moment, dt, nullptr);
      const double ft  = std::abs(out.f[1]);
      EXPECT_NEAR(out.f[0], fn, 1e-12 * fn);
      EXPECT_LE(ft, limit * (1.0 + 1e-12)) << "step " << k;
      if (k <= 100)
        {
          EXPECT_FALSE(out.sliding) << "step " << k;
          EXPECT_NEAR(ft, kt * v * dt * k, 1e-9 * ft) << "step " << k;
        }
      else
        {
          EXPECT_TRUE(out.sliding) << "step " << k;
          EXPECT_NEAR(ft, limit, 1e-12 * limit) << "step " << k;
        }
      EXPECT_LT(out.f[1], 0.0); // opposes the motion of j relative to i
    }
}

TYPED_TEST(ContactLawContract, TangentialForceSticksThenSlipsAtTheCoulombLimit2D) { stick_then_slip<TypeParam, 2>(); }
TYPED_TEST(ContactLawContract, TangentialForceSticksThenSlipsAtTheCoulombLimit3D) { stick_then_slip<TypeParam, 3>(); }

template <class Law, int dim>
void dissipation_and_energy_balance()
{
  // An oscillating overlap and a tangential back-and-forth that slides, with a dashpot: every step's
  // dissipation >= 0; the dashpot's reported dissipation is the work of the dashpot force (the force
  // with damping minus the force without); at constant overlap and no dashpot, the work put into the
  // contact = the change of its stored energy + the friction dissipation (trapezoidal work, O(dt^2)).
  const auto   damped = parameters<Law>(0.3, 0.3), undamped = parameters<Law>(0.3, 0.0);
  const double kt = Law::tangential_stiffness(undamped, r_eff, overlap0);
  const double fn = Law::elastic_normal_force(undamped, r_eff, overlap0);
  const double amplitude = 4.0 * 0.3 * fn / kt; // slides on every stroke
  const int    n       = 8000;
  const double period  = 1e-3, dt = period / n;
  using F              = Features<true, false, true, false>;
  auto overlap_at      = [&](int k) { return overlap0 * (1.0 + 0.5 * std::sin(2 * pi * k / n)); };
  auto slip_at         = [&](int k) { return amplitude * std::sin(2 * pi * 1.5 * k / n); };

  auto hd = zero_history<typename Law::template History<dim>>(), hu = hd;
  Rot<dim>                            moment = RotationTraits<dim>::zero();
  ContactDissipation                  total;
  double                              dashpot_work = 0.0;
  for (int k = 1; k <= 2 * n; ++k)
    {
      const double vn = -(overlap_at(k) - overlap_at(k - 1)) / dt, vt = (slip_at(k) - slip_at(k - 1)) / dt;
      const auto   g  = geometry<dim>(overlap_at(k), unit<dim>(0), vn * unit<dim>(0) + vt * unit<dim>(1));
      ContactDissipation step;
      const auto         with    = Law::template compute<dim, F>(g, damped, hd, moment, dt, &step);
      ContactDissipation ignored;
      const auto         without = Law::template compute<dim, F>(g, undamped, hu, moment, dt, &ignored);
      EXPECT_GE(step.dashpot, 0.0) << "step " << k;
      EXPECT_GE(step.friction, 0.0) << "step " << k;
      total.dashpot += step.dashpot, total.friction += step.friction;
      dashpot_work -= (with.fn - without.fn) * vn * dt;
    }
  EXPECT_GT(total.dashpot, 0.0);
  EXPECT_GT(total.friction, 0.0);
  EXPECT_NEAR(total.dashpot, dashpot_work, 1e-9 * total.dashpot);

  auto h = zero_history<typename Law::template History<dim>>();
  ContactDissipation                  friction;
  double                              work = 0.0;
  Vec<dim>                            f_before = fn * unit<dim>(0);
  const double e_start = Law::elastic_energy(undamped, h, moment, overlap0, r_eff);
  for (int k = 1; k <= 2 * n; ++k)
    {
      const double vt  = (slip_at(k) - slip_at(k - 1)) / dt;
      const auto   g   = geometry<dim>(overlap0, unit<dim>(0), vt * unit<dim>(1));
      const auto   out = Law::template compute<dim, F>(g, undamped, h, moment, dt, &friction);
      work -= 0.5 * (f_before + out.f).dot(g.v_rel) * dt;
      f_before = out.f;
    }
  const double stored = Law::elastic_energy(undamped, h, moment, overlap0, r_eff) - e_start;
  EXPECT_GT(friction.friction, 0.0);
  EXPECT_NEAR(work, stored + friction.friction, 1e-3 * friction.friction);
}

TYPED_TEST(ContactLawContract, DissipationIsNonNegativeAndBalancesTheWork2D)
{
  dissipation_and_energy_balance<TypeParam, 2>();
}
TYPED_TEST(ContactLawContract, DissipationIsNonNegativeAndBalancesTheWork3D)
{
  dissipation_and_energy_balance<TypeParam, 3>();
}

template <class Law, int dim>
void seen_from_the_other_side()
{
  // The contact (i, j) and the same contact seen as (j, i) (normal and relative velocity reversed, the
  // spins exchanged, the history reversed) give opposite forces and couples, step after step, with
  // tangential history, a twisting and rolling pair, sliding, a dashpot and rolling resistance.
  auto p         = parameters<Law>(0.3, 0.2);
  p.rolling.mu_r = 0.05;
  using F        = Features<true, true, true, false>;
  const double dt = 1e-6;
  auto h = zero_history<typename Law::template History<dim>>(), h_other = h;
  Rot<dim>                            m = RotationTraits<dim>::zero(), m_other = RotationTraits<dim>::zero();
  for (int k = 1; k <= 400; ++k)
    {
      const double a = 0.002 * k; // the normal turns
      Vec<dim>     n = Vec<dim>::Zero();
      n[0] = std::cos(a), n[1] = std::sin(a);
      Vec<dim> v = Vec<dim>::Zero();
      v[0] = -1e-4 * std::cos(0.01 * k), v[1] = 3e-3, v[dim - 1] += 1e-3;
      auto g      = geometry<dim>(overlap0 * (1.0 + 0.3 * std::sin(0.02 * k)), n, v);
      auto spin_i = RotationTraits<dim>::zero(), spin_j = RotationTraits<dim>::zero();
      rot_component(spin_i, dim - 1) = 2.0, rot_component(spin_j, 0) = -1.5;
      g.omega_i = spin_i, g.omega_j = spin_j;
      auto other = geometry<dim>(g.overlap, Vec<dim>(-n), Vec<dim>(-v));
      other.omega_i = spin_j, other.omega_j = spin_i;
      ContactDissipation d, d_other;
      const auto         out       = Law::template compute<dim, F>(g, p, h, m, dt, &d);
      const auto         out_other = Law::template compute<dim, F>(other, p, h_other, m_other, dt, &d_other);
      const double       scale     = out.f.norm();
      ASSERT_LT((out.f + out_other.f).norm(), 1e-12 * scale) << "step " << k;
      ASSERT_LT(std::sqrt(squared_norm(Rot<dim>(out.couple + out_other.couple))),
                1e-12 * (std::sqrt(squared_norm(out.couple)) + 1e-300))
        << "step " << k;
      ASSERT_EQ(out.sliding, out_other.sliding) << "step " << k;
      ASSERT_NEAR(out.fn, out_other.fn, 1e-12 * std::abs(out.fn));
      ASSERT_NEAR(d.friction + d.dashpot + d.rolling, d_other.friction + d_other.dashpot + d_other.rolling,
                  1e-12 * (d.friction + d.dashpot + d.rolling) + 1e-300);
    }
  auto reversed = h_other;
  Law::reverse(reversed);
  const auto difference = reversed.ft - h.ft;
  EXPECT_LT(std::sqrt(squared_norm(Rot<dim>(difference))), 1e-12 * std::sqrt(squared_norm(h.ft)));
}

TYPED_TEST(ContactLawContract, IsSymmetricSeenFromTheOtherParticle2D) { seen_from_the_other_side<TypeParam, 2>(); }
TYPED_TEST(ContactLawContract, IsSymmetricSeenFromTheOtherParticle3D) { seen_from_the_other_side<TypeParam, 3>(); }

TYPED_TEST(ContactLawContract, ParametersAreValidatedByEntry)
{
  // The defaults of every entry are valid; each entry with a range refuses a value outside it by name.
  using Law = TypeParam;
  typename Law::Parameters p;
  EXPECT_NO_THROW(validate_law_parameters<Law>(p));
  for (const auto &e : Law::parameter_entries())
    {
      EXPECT_EQ(std::stod(e.default_value), e.value(p)) << e.name << ": the prm default is the struct's default";
      auto bad      = p;
      e.field(bad) = -2.0;
      if (e.valid(-2.0))
        continue;
      try
        {
          validate_law_parameters<Law>(bad);
          ADD_FAILURE() << e.name << " = -2 accepted";
        }
      catch (const InputError &error)
        {
          EXPECT_NE(std::string(error.what()).find(e.name), std::string::npos) << error.what();
        }
    }
}
