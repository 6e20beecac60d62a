// The engine as a whole: stresses of hand-computable arrangements, kinematics of the cell,
// conservation laws, contact histories through list rebuilds, energy balance, error reports.
#include "test_helpers.h"
#include <fe2dem/micro/time_step_limit.h>

#include <gtest/gtest.h>

#include <unsupported/Eigen/MatrixFunctions>

#include <map>

using namespace fe2dem::micro;
using namespace fe2dem::micro::testing;

namespace
{
  LinearSpringDashpot::Parameters frictionless(double kn = 1e5)
  {
    LinearSpringDashpot::Parameters law;
    law.kn = kn, law.kt = 0.5 * kn, law.friction = 0.0, law.damping_ratio = 0.0;
    return law;
  }

  /// 2^dim particles of radius r on a simple cubic (square) lattice of spacing a in a cell of edge 2a.
  template <int dim>
  Packing<dim> lattice(double r, double a)
  {
    Packing<dim> p;
    p.cell = PeriodicCell<dim>(2.0 * a * Mat<dim>::Identity());
    for (int c = 0; c < (1 << dim); ++c)
      {
        Vec<dim> x;
        for (int k = 0; k < dim; ++k)
          x[k] = (((c >> k) & 1) + 0.5) * a;
        p.x.push_back(x);
        p.radius.push_back(r);
      }
    return p;
  }
} // namespace

TEST(Stress, SquareLatticeOfDisksByHand)
{
  // 4 disks, spacing a = 2r - delta, each with 4 contacts: Nc = 8, 4 along x with f = k_n delta and
  // l = a e_x. sigma_xx = -(1/V) sum f_x l_x = -4 k_n delta a / (4 a^2 t) = -k_n delta / (a t).
  const double r = 1e-3, delta = 1e-5, a = 2 * r - delta, t = 2e-3;
  Packing<2>   p = lattice<2>(r, a);
  DemSystem<2, LinearSpringDashpot> s(p.cell, p.x, p.radius, frictionless(), integration(1e-6, t));
  s.compute_forces();
  EXPECT_EQ(s.n_touching(), 8u);
  const double expected = -1e5 * delta / (a * t);
  EXPECT_NEAR(s.stress()(0, 0), expected, 1e-12 * std::abs(expected));
  EXPECT_NEAR(s.stress()(1, 1), expected, 1e-12 * std::abs(expected));
  EXPECT_NEAR(s.stress()(0, 1), 0.0, 1e-12 * std::abs(expected));
  const auto d = s.diagnostics();
  EXPECT_DOUBLE_EQ(d.coordination, 4.0);
  EXPECT_NEAR(d.fabric(0, 0), 0.5, 1e-15); // half of the normals along x
  EXPECT_NEAR(d.packing_fraction, 4 * M_PI * r * r / (4 * a * a), 1e-14);
  EXPECT_NEAR(d.pressure, -expected, 1e-12 * std::abs(expected));
  EXPECT_LT(d.unbalanced_force_ratio, 1e-12); // a perfect lattice is in equilibrium
}

TEST(Stress, SimpleCubicSpheresByHand)
{
  // 8 spheres, 24 contacts, 8 along each axis: sigma_xx = -8 k_n delta a / (8 a^3) = -k_n delta / a^2
  const double r = 1e-3, delta = 2e-5, a = 2 * r - delta;
  Packing<3>   p = lattice<3>(r, a);
  DemSystem<3, LinearSpringDashpot> s(p.cell, p.x, p.radius, frictionless(), integration(1e-6));
  s.compute_forces();
  EXPECT_EQ(s.n_touching(), 24u);
  const double expected = -1e5 * delta / (a * a);
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(s.stress()(k, k), expected, 1e-12 * std::abs(expected));
  EXPECT_NEAR(s.diagnostics().mechanical_coordination, 6.0, 1e-14);
}

TEST(Stress, KineticTermOfVelocityFluctuations)
{
  // two free particles moving with +-v along x: sigma_kin = -(1/V) sum m (v - <v>) (x) (v - <v>)
  Packing<3>            p  = pair<3>(1e-3, 5e-3);
  IntegrationParameters ip = integration(1e-6);
  ip.kinetic_stress        = true;
  DemSystem<3, LinearSpringDashpot> s(p.cell, p.x, p.radius, frictionless(), ip);
  s.particles().v[0] = Vec<3>(0.3, 0, 0), s.particles().v[1] = Vec<3>(-0.1, 0, 0); // mean 0.1
  s.step(s.cell().matrix());
  const double m = s.particles().mass[0];
  EXPECT_NEAR(s.stress()(0, 0), -2 * m * 0.2 * 0.2 / s.cell().volume(), 1e-12);
  EXPECT_EQ(s.stress()(1, 1), 0.0);
}

TEST(Kinematics, ConstantVelocityGradientReproducesTheCellAndTheAffineMotion)
{
  // A contact-free gas under constant L: H(t) = exp(L t) H0 (evaluated from the path, to round-off),
  // every particle at x(t) = exp(L t) x0, and the engine's step velocity gradient equal to L up to the
  // O(dt^2) of the midpoint rule (H_{n+1} - H_n) H_{n+1/2}^{-1} / dt.
  Mat<3> L;
  L << 0.3, 1.2, -0.4, 0.1, -0.5, 0.7, 0.2, -0.3, 0.2;
  L *= 100.0; // s^-1: a strain of order 0.2 over the run
  Packing<3> p = lattice_gas<3>(27, 0.9e-3, 1.1e-3, 0.05, 1);
  DemSystem<3, LinearSpringDashpot> s(p.cell, p.x, p.radius, frictionless(), integration(1e-6));
  const Mat<3>   H0 = s.cell().matrix();
  std::vector<Vec<3>> x0(27);
  for (uint32_t id = 0; id < 27; ++id)
    x0[id] = s.particles().x[s.index_of(id)];
  Mat<3> incremental = H0;
  const int n_steps = 2000;
  for (int k = 1; k <= n_steps; ++k)
    {
      s.step(constant_velocity_gradient_path<3>(L, k * 1e-6, H0));
      incremental = (Mat<3>::Identity() + L * 1e-6) * incremental;
      ASSERT_EQ(s.n_touching(), 0u);
    }
  const Mat<3> exact = (L * (n_steps * 1e-6)).exp() * H0;
  EXPECT_LT((s.cell().matrix() - exact).norm(), 1e-15 * exact.norm());
  EXPECT_GT((incremental - exact).norm(), 1e-6 * exact.norm()); // what accumulating (I + L dt) would give
  EXPECT_LT((s.velocity_gradient() - L).norm(), 1e-5 * L.norm());
  const Mat<3> F = exact * H0.inverse();
  for (uint32_t id = 0; id < 27; ++id)
    EXPECT_LT((s.particles().x[s.index_of(id)] - F * x0[id]).norm(), 1e-14) << id;
}

TEST(Conservation, MomentumWithFrictionAndRotation)
{
  // Contact forces come in equal and opposite pairs: total momentum is conserved to round-off with
  // friction, dashpots and rotations (no local damping, which is not pairwise).
  Packing<3> p = lattice_gas<3>(216, 0.9e-3, 1.1e-3, 0.35, 3);
  LinearSpringDashpot::Parameters law;
  law.kn = 1e5, law.kt = 5e4, law.friction = 0.5, law.damping_ratio = 0.2;
  DemSystem<3, LinearSpringDashpot> s(p.cell, p.x, p.radius, law, integration(4.5e-6));
  Random rng(9);
  Vec<3> momentum = Vec<3>::Zero();
  for (std::size_t i = 0; i < s.n_particles(); ++i)
    {
      s.particles().v[i]     = Vec<3>(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
      s.particles().omega[i] = Vec<3>(rng.uniform(-100, 100), 0, 0);
      momentum += s.particles().mass[i] * s.particles().v[i];
    }
  std::size_t touching = 0;
  for (int k = 0; k < 3000; ++k)
    {
      s.step(s.cell().matrix());
      touching += s.n_touching();
    }
  ASSERT_GT(touching, 3000u); // collisions did happen
  Vec<3> after = Vec<3>::Zero();
  double scale = 0.0;
  for (std::size_t i = 0; i < s.n_particles(); ++i)
    {
      after += s.particles().mass[i] * s.particles().v[i];
      scale += s.particles().mass[i] * s.particles().v[i].norm();
    }
  EXPECT_LT((after - momentum).norm(), 1e-13 * scale);
}

TEST(Conservation, EnergyWithoutDampingAndFrictionStaysBounded)
{
  // Leapfrog is symplectic: with conservative contacts (no friction, dashpot or local damping) the
  // energy of a vibrating dense packing oscillates without drift. The step is t_c/30 of a contact
  // (dt = 1e-6 s): at the peer benchmark's coarse 4.5e-6 s (t_c/7) rattlers gain energy in every
  // collision (measured: +21% over 0.09 s, against 0.2% at 1e-6 s), which damping removes in practice.
  auto seed = dense_packing<2>(200, 1e5, 0.0, 4, false, 0.0);
  auto law  = seed.law_parameters();
  law.damping_ratio = 0.0;
  auto ip           = seed.integration_parameters();
  ip.time_step      = 1e-6;
  DemSystem<2, LinearSpringDashpot> s(PeriodicCell<2>(seed.cell().matrix()), seed.particles().x,
                                      seed.particles().radius, law, ip);
  Random rng(2);
  for (std::size_t i = 0; i < s.n_particles(); ++i)
    s.particles().v[i] = Vec<2>(rng.uniform(-2e-2, 2e-2), rng.uniform(-2e-2, 2e-2));
  const double e0 = s.kinetic_energy() + s.elastic_energy();
  double       worst = 0.0, early = 0.0, late = 0.0;
  const int    n = 40000, window = n / 10;
  for (int k = 0; k < n; ++k)
    {
      s.step(s.cell().matrix());
      const double e = s.kinetic_energy() + s.elastic_energy();
      worst          = std::max(worst, std::abs(e - e0) / e0);
      if (k < window)
        early += e / window;
      if (k >= n - window)
        late += e / window;
    }
  EXPECT_GT(s.n_touching(), s.n_particles()); // still a dense contact network
  EXPECT_LT(worst, 5e-3);
  EXPECT_LT(std::abs(late - early) / e0, 2e-3) << "drift";
}

namespace
{
  /// A frictional packing with rolling resistance, sheared and compressed for the given steps, so that
  /// contacts carry tangential springs and rolling couples and particles have crossed the cell boundary.
  DemSystem<3, LinearSpringDashpot> sheared_with_rolling_resistance(int steps)
  {
    auto s = dense_packing<3>(300, 1e5, 0.5, 8);
    auto law         = s.law_parameters();
    law.rolling.mu_r = 0.1;
    s.set_law_parameters(law);
    const Mat<3> H0 = s.cell().matrix();
    for (int k = 1; k <= steps; ++k)
      {
        Mat<3> F = Mat<3>::Identity();
        F(0, 1)  = 2e-5 * k;
        F(1, 1)  = 1.0 - 1e-5 * k;
        s.step(F * H0);
      }
    return s;
  }
} // namespace

TEST(ContactHistory, KeptThroughNeighbourListRebuilds)
{
  // A forced rebuild (wrap, spatial re-sort, new pair search) must keep every tangential force and
  // every rolling-resistance couple, seen as acting on the particle with the larger id.
  auto s = sheared_with_rolling_resistance(3000);
  s.compute_forces();
  auto snapshot = [&](bool moments) {
    std::map<std::pair<uint32_t, uint32_t>, Vec<3>> values;
    const auto &p = s.particles();
    for (std::size_t c = 0; c < s.pairs().size(); ++c)
      {
        const Vec<3>   v = moments ? s.rolling_moments()[c] : s.histories()[c].ft;
        const uint32_t a = p.id[s.pairs().i[c]], b = p.id[s.pairs().j[c]];
        if (v.squaredNorm() == 0.0)
          continue;
        values[{std::min(a, b), std::max(a, b)}] = a < b ? v : Vec<3>(-v);
      }
    return values;
  };
  const auto before = snapshot(false), moments_before = snapshot(true);
  ASSERT_GT(before.size(), 300u);
  ASSERT_GT(moments_before.size(), 300u);
  auto reference = s; // continues without the forced rebuild
  const auto ids_before = s.particles().id;
  s.rebuild_neighbor_list();
  ASSERT_NE(s.particles().id, ids_before) << "the rebuild should re-sort, so that rows change orientation";
  for (const auto &[what, was, now] : {std::make_tuple("tangential force", before, snapshot(false)),
                                       std::make_tuple("rolling couple", moments_before, snapshot(true))})
    {
      ASSERT_EQ(was.size(), now.size()) << what;
      for (const auto &[key, f] : was)
        {
          ASSERT_TRUE(now.count(key)) << what << " " << key.first << "-" << key.second;
          EXPECT_EQ((now.at(key) - f).norm(), 0.0) << what << " " << key.first << "-" << key.second;
        }
    }
  // and the runs continue alike (summation order differs after re-sorting: round-off only)
  for (int k = 0; k < 200; ++k)
    {
      s.step(s.cell().matrix());
      reference.step(reference.cell().matrix());
    }
  EXPECT_LT((s.stress() - reference.stress()).norm(), 1e-9 * reference.stress().norm());
}

TEST(ContactHistory, KeptThroughVerletListRefilters)
{
  // A refilter takes the Verlet list again from the search rows: every tangential force and rolling
  // couple stays with its contact, and the run goes on as it would have without it (same particle
  // order, same touching rows in the same order; round-off only where a chunk of rows changes between
  // the twist's series and its exact form).
  auto s = sheared_with_rolling_resistance(2000);
  ASSERT_GT(s.n_refilters(), 0u) << "the shear should have refiltered the list on its own";
  s.compute_forces();
  auto histories = [](const DemSystem<3, LinearSpringDashpot> &system) {
    std::map<std::tuple<uint32_t, uint32_t, uint8_t>, std::pair<Vec<3>, Vec<3>>> values;
    for (std::size_t c = 0; c < system.pairs().size(); ++c)
      values[{system.pairs().i[c], system.pairs().j[c], system.pairs().image[c]}] = {system.histories()[c].ft,
                                                                                   system.rolling_moments()[c]};
    return values;
  };
  auto reference = s;
  s.refilter_verlet_list();
  ASSERT_NE(s.pairs().size(), reference.pairs().size()) << "the positions have moved since the last refilter";
  const auto now = histories(s), was = histories(reference);
  std::size_t loaded = 0;
  for (const auto &[key, value] : was)
    if (value.first.squaredNorm() > 0.0 || value.second.squaredNorm() > 0.0)
      {
        ++loaded;
        ASSERT_TRUE(now.count(key)) << "contact " << std::get<0>(key) << "-" << std::get<1>(key) << " dropped";
        EXPECT_EQ(now.at(key), value);
      }
  ASSERT_GT(loaded, 300u);
  for (int k = 0; k < 200; ++k)
    {
      s.step(s.cell().matrix());
      reference.step(reference.cell().matrix());
    }
  EXPECT_LT((s.stress() - reference.stress()).norm(), 1e-12 * reference.stress().norm());
}

namespace
{
  /// Touching pairs of the current configuration by an all-pairs search (minimum image; the cells of
  /// the test are wide enough that no pair touches through two images).
  template <int dim>
  std::size_t touching_pairs_all_pairs(const DemSystem<dim, LinearSpringDashpot> &s)
  {
    const auto &p = s.particles();
    std::size_t n = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::size_t j = i + 1; j < p.size(); ++j)
        n += s.cell().minimum_image(p.s[j] - p.s[i]).norm() < p.radius[i] + p.radius[j];
    return n;
  }

  /// A Verlet skin of 0.01 r_min (refiltered every few steps) under a search skin only 0.04 r_min wider,
  /// through a fast shear: if the refilter bound (needs_refilter) or the search bound (needs_search)
  /// let a pair come within contact unseen, the all-pairs count would exceed the force pass's.
  template <int dim>
  void check_two_level_list(double shear_per_step, int steps)
  {
    auto                  packed = dense_packing<dim>(dim == 2 ? 200 : 300, 1e5, 0.5, 12);
    IntegrationParameters ip     = packed.integration_parameters();
    ip.skin_ratio = 0.01, ip.search_skin_ratio = 0.05;
    DemSystem<dim, LinearSpringDashpot> s(PeriodicCell<dim>(packed.cell().matrix()), packed.particles().x,
                                          packed.particles().radius, packed.law_parameters(), ip);
    const Mat<dim> H0 = s.cell().matrix();
    for (int k = 1; k <= steps; ++k)
      {
        Mat<dim> F = Mat<dim>::Identity();
        F(0, 1)    = shear_per_step * k;
        s.step(F * H0);
        if (k % 5 == 0)
          {
            s.compute_forces(); // the pass of the next step: it counts the rows that touch now
            ASSERT_EQ(s.n_touching(), touching_pairs_all_pairs(s)) << "step " << k;
          }
      }
    EXPECT_GT(s.n_refilters(), 50u);
    EXPECT_GT(s.n_rebuilds(), 3u) << "the searches should have been renewed during the shear";
    EXPECT_GT(s.n_touching(), s.n_particles()) << "a dense packing";
  }
} // namespace

TEST(VerletList, TwoLevelListMissesNoTouchingPair3D) { check_two_level_list<3>(1e-4, 3000); }
TEST(VerletList, TwoLevelListMissesNoTouchingPairInACellShearedPast45Degrees2D)
{
  check_two_level_list<2>(4e-4, 3000); // gamma = 1.2: 50 degrees
}

namespace
{
  /// Sets every spin to (omega, 0, 0) and every tangential history to f0 (a visit_state visitor).
  struct SetSpinAndHistory
  {
    double omega;
    Vec<3> f0;
    void operator()(const char *name, std::vector<Vec<3>> &v)
    {
      if (std::string(name) == "particles/omega")
        for (auto &w : v)
          w = Vec<3>(omega, 0.0, 0.0);
    }
    void operator()(const char *name, std::vector<DemSystem<3, LinearSpringDashpot>::StoredHistory> &v)
    {
      if (std::string(name) == "contacts/history")
        for (auto &h : v)
          h.history.ft = f0;
    }
    void operator()(const char *name, bool &b)
    {
      if (std::string(name) == "step/forces_current")
        b = false;
    }
    template <class T>
    void operator()(const char *, T &)
    {}
  };

  /// Two touching spheres along x, both spinning about x at omega, with the tangential history f0 (normal to
  /// x): the history after one force pass.
  Vec<3> history_after_twist(double omega, const Vec<3> &f0)
  {
    using System = DemSystem<3, LinearSpringDashpot>;
    LinearSpringDashpot::Parameters law;
    law.kn = 1e5, law.kt = 5e4, law.friction = 0.5, law.damping_ratio = 0.0;
    IntegrationParameters ip;
    ip.time_step = 1e-6;
    const PeriodicCell<3> cell(1e-2 * Mat<3>::Identity());
    System s(cell, {Vec<3>(4e-3, 5e-3, 5e-3), Vec<3>(5.9e-3, 5e-3, 5e-3)}, {1e-3, 1e-3}, law, ip);
    s.compute_forces();
    s.visit_state(SetSpinAndHistory{omega, f0});
    s.compute_forces();
    EXPECT_EQ(s.n_touching(), 1u);
    return s.histories().at(0).ft;
  }
} // namespace

TEST(ContactHistory, TwistedByTheMidpointRotationAtAnySpinRate)
{
  // Spin about the normal gives no relative velocity at the contact point (v_rel = 0), so one pass only
  // turns the history about n by the Cayley (midpoint) rotation of the mean spin over dt (contact_law.h,
  // rotate_with_contact): h -> R(phi) h with tan(phi / 2) = omega dt / 2, at a small and a large angle.
  const Vec<3> f0(0.0, 3e-3, 4e-3);
  for (const double theta : {5e-4, 0.3})
    {
      const Vec<3> h        = history_after_twist(theta / 1e-6, f0);
      const double phi      = 2.0 * std::atan(0.5 * theta);
      const Vec<3> expected = std::cos(phi) * f0 + std::sin(phi) * Vec<3>(1.0, 0.0, 0.0).cross(f0);
      EXPECT_LT((h - expected).norm(), 1e-14 * f0.norm()) << "theta = " << theta << ": " << h.transpose();
    }
}

namespace
{
  /// Shears a frictional packing so that contacts carry tangential springs, relaxes it at rest, then
  /// rotates the cell rigidly by 90 degrees about the axis in n steps (H = exp(W t) H1) beside an
  /// unrotated copy; returns |sigma - Q sigma_fixed Q^T| / |sigma|.
  template <int dim>
  double rotation_error(DemSystem<dim, LinearSpringDashpot> s, const Mat<dim> &W, int n)
  {
    const Mat<dim> H0 = s.cell().matrix();
    for (int k = 1; k <= 2000; ++k)
      {
        Mat<dim> F = Mat<dim>::Identity();
        F(0, 1)    = 1e-5 * k;
        s.step(F * H0);
      }
    s.set_local_damping(0.5);
    relax(s, 1e-4, 20000);
    s.set_local_damping(0.0);
    s.zero_velocities();
    auto           fixed = s;
    const Mat<dim> H1    = s.cell().matrix();
    const double   angle = 0.5 * M_PI, rate = angle / (n * s.time_step());
    for (int k = 1; k <= n; ++k)
      {
        s.step(constant_velocity_gradient_path<dim>(Mat<dim>(rate * W), k * s.time_step(), H1));
        fixed.step(H1);
      }
    s.compute_forces(), fixed.compute_forces(); // stresses at the final angle
    std::size_t with_spring = 0; // the rotation must carry tangential springs
    for (const auto &h : fixed.histories())
      with_spring += squared_norm(h.ft) > 0.0;
    EXPECT_GT(with_spring, fixed.n_touching() / 2) << "no tangential springs to rotate";
    const Mat<dim> Q        = (W * angle).exp();
    const Mat<dim> expected = Q * fixed.stress() * Q.transpose();
    return (s.stress() - expected).norm() / expected.norm();
  }
} // namespace

TEST(Objectivity, RigidRotationOfTheCellRotatesTheStress)
{
  // sigma -> Q sigma Q^T with the tangential springs carried by their contacts (the Cayley rotation of the
  // mean spin, contact_law.h) and the velocity fluctuations and spins turned with the cell's spin
  // (DemSystem::integrate): the packing, at rest to an unbalanced force ratio of 1e-4 only, moves under
  // its residual forces while it turns. Measured: 1.2e-10 (2D, 1000 steps), 1e-12 (3D, 2000 steps); with
  // first-order transport and unrotated fluctuations they were 1e-8 and 1e-3.
  Mat<2> W2;
  W2 << 0, -1, 1, 0;
  EXPECT_LT(rotation_error(dense_packing<2>(300, 1e5, 0.5, 5, false, 0.0), W2, 1000), 1e-9);
  const Vec<3> axis = Vec<3>(1, 2, 2) / 3.0;
  Mat<3>       W3;
  W3 << 0, -axis[2], axis[1], axis[2], 0, -axis[0], -axis[1], axis[0], 0;
  EXPECT_LT(rotation_error(dense_packing<3>(300, 1e5, 0.5, 6, false, 0.0), W3, 2000), 1e-10);
}

TEST(EnergyBalance, ClosesOnAShearedDensePacking)
{
  // boundary work = elastic + friction + dashpot + local damping + kinetic (+ initial), within 1% of
  // the boundary work, on 2D and 3D packings sheared to 2% with friction, dashpots and local damping.
  auto check = [](auto s, const char *name) {
    constexpr int dim = std::decay_t<decltype(s.cell().matrix())>::RowsAtCompileTime;
    const Mat<dim> H0 = s.cell().matrix();
    for (int k = 1; k <= 4000; ++k)
      {
        Mat<dim> F = Mat<dim>::Identity();
        F(0, 1)    = 5e-6 * k;
        s.step(F * H0);
      }
    const EnergyBalance e = s.energy_balance();
    EXPECT_GT(e.boundary_work, 0.0) << name;
    EXPECT_GT(e.friction, 0.05 * e.boundary_work) << name << ": sliding should dissipate";
    if (std::string(name).find("rolling") != std::string::npos)
      {
        EXPECT_GT(e.rolling, 0.0) << name << ": rolling at the cap should dissipate";
      }
    EXPECT_LT(std::abs(e.residual()), 1e-2 * e.boundary_work)
      << name << ": W = " << e.boundary_work << " elastic " << e.elastic << " friction " << e.friction
      << " dashpot " << e.dashpot << " local " << e.local_damping << " kinetic " << e.kinetic << " initial "
      << e.initial;
  };
  check(dense_packing<2>(400, 1e5, 0.5, 12, true, 0.1), "2D");
  check(dense_packing<3>(400, 1e5, 0.5, 13, true, 0.1), "3D");
  // with rolling resistance: its moments live beside the histories, change sign with a row's
  // orientation at rebuilds and store k_r-elastic energy (a wrong sign would feed energy in)
  auto rolling = [](auto s) {
    auto law         = s.law_parameters();
    law.rolling.mu_r = 0.1;
    s.set_law_parameters(law);
    return s;
  };
  check(rolling(dense_packing<2>(400, 1e5, 0.5, 14, true, 0.1)), "2D rolling");
  check(rolling(dense_packing<3>(400, 1e5, 0.5, 15, true, 0.1)), "3D rolling");
}

TEST(EnergyBalance, BookkeepingChangesTheTrajectoryAtRoundOffOnly)
{
  // The same packing stepped with and without energy tracking. The two code paths may round
  // differently (-ffp-contract=fast fuses multiply-adds per instantiation), so after 200 sheared
  // steps the positions agree to round-off amplified by the dynamics, not bitwise.
  const auto prepared = dense_packing<2>(200, 1e5, 0.5, 21);
  auto       ip       = prepared.integration_parameters();
  auto run = [&](bool track) {
    ip.track_energy = track;
    DemSystem<2, LinearSpringDashpot> s(prepared.cell(), prepared.particles().x, prepared.particles().radius,
                                        prepared.law_parameters(), ip);
    const Mat<2> H0 = s.cell().matrix();
    for (int k = 1; k <= 200; ++k)
      {
        Mat<2> F = Mat<2>::Identity();
        F(0, 1)  = 5e-6 * k;
        s.step(F * H0);
      }
    return s;
  };
  const auto on = run(true), off = run(false);
  double     worst = 0;
  for (std::size_t i = 0; i < on.n_particles(); ++i)
    worst = std::max(worst, (on.particles().x[i] - off.particles().x[i]).norm());
  EXPECT_LT(worst, 1e-12 * 1e-3) << "largest position difference " << worst << " m";
  EXPECT_LT((on.diagnostics().stress - off.diagnostics().stress).norm(), 1e-8 * off.diagnostics().stress.norm());
}

TEST(TimeStep, CriticalEstimateFollowsStiffnessDensityAndDamping)
{
  Packing<3> p = lattice_gas<3>(27, 0.9e-3, 1.1e-3, 0.2, 1);
  auto dt_c = [&](double kn, double density, double beta) {
    LinearSpringDashpot::Parameters law = frictionless(kn);
    law.damping_ratio                   = beta;
    IntegrationParameters ip            = integration(1e-9);
    ip.density                          = density;
    return DemSystem<3, LinearSpringDashpot>(p.cell, p.x, p.radius, law, ip).critical_time_step();
  };
  const double base = dt_c(1e5, 2650, 0.0);
  EXPECT_NEAR(dt_c(4e5, 2650, 0.0), 0.5 * base, 1e-12 * base);   // ~ 1/sqrt(k)
  EXPECT_NEAR(dt_c(1e5, 4 * 2650, 0.0), 2 * base, 1e-12 * base); // ~ sqrt(m)
  EXPECT_NEAR(dt_c(1e5, 2650, 0.3), base * (std::sqrt(1.09) - 0.3), 1e-12 * base);
  // the peer benchmark's dt = 0.5 sqrt(m_min / k_n) is accepted, twice the estimate is refused
  const double m_min = 2650.0 * 4.0 / 3.0 * M_PI * std::pow(0.9e-3, 3);
  EXPECT_LT(0.5 * std::sqrt(m_min / 1e5), 0.9 * base);
}

TEST(TimeStep, TooLargeIsRefusedWithTheParameterName)
{
  Packing<3> p = lattice_gas<3>(27, 0.9e-3, 1.1e-3, 0.2, 1);
  try
    {
      DemSystem<3, LinearSpringDashpot> s(p.cell, p.x, p.radius, frictionless(), integration(1e-4));
      FAIL() << "accepted a time step of 1e-4 s";
    }
  catch (const InputError &e)
    {
      EXPECT_NE(std::string(e.what()).find("'time step'"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("critical"), std::string::npos) << e.what();
    }
}

TEST(Failures, NonFiniteStateIsReportedWithStepAndParticle)
{
  Packing<3> p = lattice_gas<3>(27, 0.9e-3, 1.1e-3, 0.2, 1);
  DemSystem<3, LinearSpringDashpot> s(p.cell, p.x, p.radius, frictionless(), integration(1e-6));
  s.step(s.cell().matrix());
  s.particles().v[s.index_of(13)][1] = std::nan("");
  try
    {
      s.step(s.cell().matrix());
      FAIL();
    }
  catch (const SimulationError &e)
    {
      EXPECT_NE(std::string(e.what()).find("step 2"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("particle 13"), std::string::npos) << e.what();
    }
}

TEST(Failures, UnstableTimeStepEndsInARunawayReportNotInNaN)
{
  // With the time-step checks off (as the stability study does) a dense packing at 4x the stable step
  // blows up; the run must stop with a report before any non-finite number appears.
  Packing<2> p = lattice_gas<2>(400, 0.9e-3, 1.1e-3, 0.6, 4, 2e-3);
  DemSystem<2, LinearSpringDashpot> s(p.cell, p.x, p.radius, frictionless(), integration(1e-6, 2e-3));
  s.set_time_step_unchecked(3.6e-5);
  Random rng(2);
  for (std::size_t i = 0; i < s.n_particles(); ++i)
    s.particles().v[i] = Vec<2>(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
  try
    {
      for (int k = 0; k < 100000; ++k)
        s.step(s.cell().matrix());
      FAIL() << "no report";
    }
  catch (const SimulationError &e)
    {
      EXPECT_NE(std::string(e.what()).find("runaway kinetic energy"), std::string::npos) << e.what();
    }
}

namespace
{
  /// Servo compaction of a prepared frictional packing from 100 kPa to 1 MPa at dt = ratio x the critical
  /// time step estimate, the check switched off: the engine's report, or "" when it stays stable.
  template <int dim>
  std::string compaction_at(double ratio)
  {
    auto s = dense_packing<dim>(dim == 2 ? 150 : 100, 1e5, 0.5, 31, false, 0.0);
    s.zero_velocities();
    s.compute_forces();
    s.set_time_step_unchecked(ratio * s.critical_time_step());
    s.reset_energy_balance();
    CompactionParameters cp;
    cp.target_pressure = 1e6, cp.max_steps = 8000;
    try
      {
        compress_isotropic(s, cp);
      }
    catch (const SimulationError &e)
      {
        return e.what();
      }
    return "";
  }
} // namespace

TEST(Failures, TheCriticalTimeStepEstimateIsConservativeAndInstabilityIsReported)
{
  // issue 29, 1 (bench/time_step_stability.cc measures the real limit: 1.32-1.35 x the estimate for these
  // packings): at the safety factor's 0.9 x the estimate a compaction is stable; at 2 x it blows up and
  // the run stops with the runaway named, never a NaN written
  EXPECT_EQ(compaction_at<2>(0.9), "");
  EXPECT_EQ(compaction_at<3>(0.9), "");
  for (const std::string &report : {compaction_at<2>(2.0), compaction_at<3>(2.0)})
    EXPECT_NE(report.find("runaway kinetic energy"), std::string::npos) << report;
}

TEST(SceneFeatures, FrictionlessScenesDoNotIntegrateRotations)
{
  // mu = 0 and no rolling resistance: no torque pass, angular velocities are left untouched.
  Packing<2> p = lattice_gas<2>(100, 0.9e-3, 1.1e-3, 0.6, 4, 2e-3);
  DemSystem<2, LinearSpringDashpot> s(p.cell, p.x, p.radius, frictionless(), integration(4e-6, 2e-3));
  for (std::size_t i = 0; i < s.n_particles(); ++i)
    s.particles().omega[i] = 1.0, s.particles().v[i] = Vec<2>(0.3, -0.2) * (i % 3 == 0 ? 1.0 : -0.5);
  for (int k = 0; k < 500; ++k)
    s.step(s.cell().matrix());
  for (std::size_t i = 0; i < s.n_particles(); ++i)
    EXPECT_EQ(s.particles().omega[i], 1.0);
}

TEST(TimeStep, TheNetworkEstimateIsExactOnASquareLattice)
{
  // frictionless disks on a square lattice, 4 contacts each: the fastest mode moves neighbours along a
  // row in antiphase, omega_max^2 = 4 k/m, dt_c = 2/omega_max = sqrt(m/k); the network's estimate and
  // the linearized limit both give it
  const double r = 1e-3, L = 2 * r * (1 - 1e-3), kn = 1e5, thickness = 2e-3;
  Packing<2>   p;
  p.cell = PeriodicCell<2>(4 * L * Mat<2>::Identity());
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b)
      p.x.push_back(Vec<2>((a + 0.5) * L, (b + 0.5) * L)), p.radius.push_back(r);
  const DemSystem<2, LinearSpringDashpot> s(p.cell, p.x, p.radius, frictionless(kn), integration(1e-7, thickness));
  const double m = 2650.0 * M_PI * r * r * thickness;
  EXPECT_NEAR(s.network_critical_time_step(), std::sqrt(m / kn), 1e-8 * std::sqrt(m / kn)); // Eigen's direct 3 x 3
  EXPECT_NEAR(linearized_critical_time_step(s), std::sqrt(m / kn), 1e-9 * std::sqrt(m / kn));
  EXPECT_EQ(s.critical_time_step(), s.network_critical_time_step());
}

TEST(TimeStep, TheNetworkEstimateIsBelowTheLinearizedLimitAndClose)
{
  // random frictional packings, every contact's spring sticking, no dashpots (the linearized limit is
  // then exact): the estimate is conservative, by less than the 25 % that a 0.9 safety factor and a
  // running check need (doc/results/2026-12-24-time-step.md: 10-19 %)
  auto check = [](auto s, const char *name) {
    auto law          = s.law_parameters();
    law.damping_ratio = 0.0;
    s.set_law_parameters(law);
    const double estimate = s.network_critical_time_step(), limit = linearized_critical_time_step(s);
    EXPECT_LE(estimate, limit) << name;
    EXPECT_GT(estimate, limit / 1.25) << name;
  };
  check(dense_packing<2>(150, 1e5, 0.5, 31), "2D");
  check(dense_packing<3>(100, 1e5, 0.5, 31), "3D");
}

namespace
{
  /// Hertz-Mindlin spheres prepared at 100 kPa, then servo-compacted to 1 MPa at dt = ratio x the
  /// estimate of the prepared state: what stopped the run (with the running check or with none), "" if
  /// nothing did; energy_created: the balance's residual over the energy supplied.
  std::string hertz_compaction_at(double ratio, bool running_check, double &energy_created)
  {
    Packing<3> gas = lattice_gas<3>(100, 0.9e-3, 1.1e-3, 0.3, 5);
    HertzMindlin::Parameters law;
    law.youngs_modulus = 1e8, law.poisson_ratio = 0.25, law.friction = 0.0;
    IntegrationParameters ip = integration(1e-7);
    ip.local_damping = 0.2, ip.track_energy = true;
    DemSystem<3, HertzMindlin> s(gas.cell, gas.x, gas.radius, law, ip);
    s.set_time_step_unchecked(0.3 * s.critical_time_step());
    CompactionParameters cp;
    cp.target_pressure = 1e5;
    compress_isotropic(s, cp);
    s.compute_forces();
    s.set_time_step_unchecked(0.3 * s.critical_time_step());
    law.friction = 0.5;
    s.set_law_parameters(law);
    s.set_local_damping(0.0);
    s.zero_velocities();
    s.compute_forces();
    s.set_time_step_unchecked(ratio * s.critical_time_step(), running_check);
    s.reset_energy_balance();
    std::string what;
    try
      {
        cp.target_pressure = 1e6, cp.max_steps = 20000;
        compress_isotropic(s, cp);
      }
    catch (const SimulationError &e)
      {
        what = e.what();
      }
    const EnergyBalance e = s.energy_balance();
    energy_created        = -e.residual() / (e.initial + std::abs(e.boundary_work));
    return what;
  }
} // namespace

TEST(Failures, ARunThatStiffensPastItsTimeStepIsStoppedBeforeItCreatesEnergy)
{
  // Hertz contacts stiffen under compaction (k ~ p^1/3): 0.95 x the estimate of the prepared state goes
  // unstable on the way to 1 MPa without a report of the engine's own (energy is created, the kinetic
  // energy stays below the runaway threshold); the running check stops it, naming the cause
  double created = 0;
  EXPECT_EQ(hertz_compaction_at(0.95, false, created), "");
  EXPECT_GT(created, 0.05) << "the unchecked run should create energy";
  const std::string report = hertz_compaction_at(0.95, true, created);
  EXPECT_NE(report.find("too stiff for 'time step'"), std::string::npos) << report;
  EXPECT_LT(created, 1e-2) << report;
  // at half the estimate it runs through, checked, and the energy balances
  EXPECT_EQ(hertz_compaction_at(0.5, true, created), "");
  EXPECT_LT(std::abs(created), 1e-2);
}
