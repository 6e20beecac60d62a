// The Rve value type: answers a strain from its committed state, deterministically; commit and
// rollback; failures reported, never averaged in.
#include "test_helpers.h"

#include <fe2dem/micro/rve.h>

#include <unsupported/Eigen/MatrixFunctions>

#include <gtest/gtest.h>

using namespace fe2dem::micro;
using namespace fe2dem::micro::testing;

namespace
{
  /// 8 frictionless spheres of radius r on a simple cubic lattice of spacing a = 2r - delta (periodic).
  DemSystem<3, LinearSpringDashpot> cubic_lattice(double r, double delta, double kn, double dt)
  {
    const double a = 2 * r - delta;
    Packing<3>   p;
    p.cell = PeriodicCell<3>(2.0 * a * Mat<3>::Identity());
    for (int c = 0; c < 8; ++c)
      {
        p.x.push_back(Vec<3>(((c & 1) + 0.5) * a, (((c >> 1) & 1) + 0.5) * a, (((c >> 2) & 1) + 0.5) * a));
        p.radius.push_back(r);
      }
    LinearSpringDashpot::Parameters law;
    law.kn = kn, law.friction = 0.0;
    return DemSystem<3, LinearSpringDashpot>(p.cell, p.x, p.radius, law, integration(dt));
  }
} // namespace

TEST(Rve, SimpleCubicLatticeUnderUniaxialStrainByHand)
{
  // 8 spheres on a simple cubic lattice (spacing a = 2r - delta), frictionless: stretching x by eps
  // changes the x contacts only, sigma_xx = -k_n (delta - a eps) / a^2 and sigma_yy = -k_n delta /
  // (a^2 (1 + eps)) (the volume grows); the lattice stays in equilibrium, so relaxation is immediate.
  const double r = 1e-3, delta = 2e-5, a = 2 * r - delta, kn = 1e5, eps = -1e-4;
  const auto   system = cubic_lattice(r, delta, kn, 1e-6);
  Rve<3, LinearSpringDashpot>       rve(system, RveParameters{});
  Mat<3>                            strain = Mat<3>::Zero();
  strain(0, 0)                             = eps;
  const auto response                      = rve.apply_strain(strain);
  ASSERT_EQ(response.status, RveStatus::converged) << response.message;
  EXPECT_NEAR(response.stress(0, 0), -kn * (delta - a * eps) / (a * a), 1e-9 * kn * delta / (a * a));
  EXPECT_NEAR(response.stress(1, 1), -kn * delta / (a * a * (1 + eps)), 1e-9 * kn * delta / (a * a));
  EXPECT_EQ(response.steps, RveParameters{}.loading_steps); // no relaxation needed
}

TEST(Rve, LoadingStrainRateSetsTheStepsFromTheLargestStrainChange)
{
  // The lattice of the test above (in equilibrium under any uniaxial strain: no relaxation steps),
  // with a strain rate instead of a step count: ceil(|d eps|_max / (rate dt)) loading steps.
  const double dt = 1e-6, rate = 0.5;
  const auto   system = cubic_lattice(1e-3, 2e-5, 1e5, dt);
  RveParameters                     rp;
  rp.loading_strain_rate = rate;
  Rve<3, LinearSpringDashpot> rve(system, rp);
  Mat<3>                      strain = Mat<3>::Zero();
  strain(0, 0)                       = -0.999e-4; // 199.8 steps at this rate
  strain(1, 1)                       = -0.4e-4;   // the smaller component does not count
  auto response                      = rve.apply_strain(strain);
  ASSERT_EQ(response.status, RveStatus::converged) << response.message;
  EXPECT_EQ(response.steps, 200u); // ceil(0.999e-4 / (0.5 1/s * 1e-6 s))
  rve.commit();
  strain(0, 0) = -1.2989e-4; // from the committed state: a change of 2.99e-5, 59.8 steps
  response     = rve.apply_strain(strain);
  ASSERT_EQ(response.status, RveStatus::converged) << response.message;
  EXPECT_EQ(response.steps, 60u);
  response = rve.apply_strain(rve.committed_strain()); // no change: one step, not zero
  EXPECT_EQ(response.steps, 1u);
  rp.loading_strain_rate = -1.0;
  EXPECT_THROW((Rve<3, LinearSpringDashpot>(system, rp)), std::exception);
}

TEST(Rve, LoadingInertialNumberSetsTheRateFromThePressureAndTheDiameter)
{
  // The lattice above carries p = k_n delta / a^2 on d = 2 r, so the inertial number I = g d sqrt(rho / p)
  // (rve.h) asks for the rate g = I / (d sqrt(rho / p)) and ceil(|d eps|_max / (g dt)) loading steps.
  const double r = 1e-3, delta = 2e-5, a = 2 * r - delta, kn = 1e5, dt = 1e-6, rho = 2650, I = 1e-3;
  auto         system = cubic_lattice(r, delta, kn, dt);
  system.compute_forces();
  const double expected_time = 2 * r * std::sqrt(rho * a * a / (kn * delta));
  EXPECT_NEAR(inertial_time(system), expected_time, 1e-12 * expected_time);
  RveParameters rp;
  rp.loading_inertial_number = I;
  Mat<3> strain              = Mat<3>::Zero();
  strain(0, 0)               = -7.3e-4;
  const double steps         = 7.3e-4 * expected_time / (I * dt); // 105.3
  ASSERT_GT(steps - std::floor(steps), 0.05);
  {
    Rve<3, LinearSpringDashpot> rve(system, rp);
    const auto                  response = rve.apply_strain(strain);
    ASSERT_EQ(response.status, RveStatus::converged) << response.message;
    EXPECT_EQ(response.steps, static_cast<unsigned long>(std::ceil(steps)));
  }
  rp.loading_steps = 50; // the most the drive takes
  {
    Rve<3, LinearSpringDashpot> rve(system, rp);
    EXPECT_EQ(rve.apply_strain(strain).steps, 50u);
  }
  // no pressure (the lattice opened: no contact), no inertial number: the loading steps
  auto open = cubic_lattice(r, -2e-5, kn, dt);
  open.compute_forces();
  EXPECT_EQ(inertial_time(open), 0.0);
  Rve<3, LinearSpringDashpot> rve(open, rp);
  EXPECT_EQ(rve.apply_strain(strain).steps, 50u);
  rp.loading_strain_rate = 1.0; // both set: refused, naming them
  try
    {
      rp.validate();
      ADD_FAILURE() << "both accepted";
    }
  catch (const std::exception &e)
    {
      EXPECT_NE(std::string(e.what()).find("'loading inertial number'"), std::string::npos) << e.what();
    }
  rp.loading_strain_rate     = 0.0;
  rp.loading_inertial_number = -1e-3;
  EXPECT_THROW(rp.validate(), std::exception);
}

TEST(Rve, AGasWithIsolatedPairsHasComeApart)
{
  // Z_m = (2 Nc - N1) / (Np - N0 - N1) is 0 when every contact joins two particles with no other
  // contact: a gas with one collision left, as on prm/rve/dilatant_path_2d.prm past 11.3 %.
  Diagnostics<2> gas;
  gas.n_contacts              = 1;
  gas.mechanical_coordination = 0.0;
  EXPECT_TRUE(came_apart<2>(gas));
  gas.n_contacts = 0;
  EXPECT_TRUE(came_apart<2>(gas));
  // a chain of three (Z_m = 2), seen on a 100-disk packing opened by 1 %: below the d + 1 = 3 contacts
  // per particle of any rigid packing (Maxwell counting)
  gas.n_contacts              = 2;
  gas.mechanical_coordination = 2.0;
  EXPECT_TRUE(came_apart<2>(gas));
  Diagnostics<3> loose;
  loose.n_contacts              = 500;
  loose.mechanical_coordination = 3.9;
  EXPECT_TRUE(came_apart<3>(loose));
}

TEST(Rve, AGasWithOneSmallRigidClusterHasComeApart)
{
  // 7 disks in a hexagon (the centre touches 6, each outer one 3: Z_m = 24 / 7 > 3) among 393 free
  // ones, as a band point of biaxial_2d was committed (8 contacts, Z_m 3.0, p 4e-4 Pa)
  const double          r = 1e-3, L = 0.08, touching = 2.0 * r * (1.0 - 1e-3), spacing = L / 24;
  std::vector<Vec<2>>   x;
  std::vector<double>   radius;
  const Vec<2>          centre(0.5 * L, 0.5 * L);
  x.push_back(centre);
  for (int k = 0; k < 6; ++k)
    x.push_back(centre + touching * Vec<2>(std::cos(k * M_PI / 3), std::sin(k * M_PI / 3)));
  for (int i = 0; x.size() < 400 && i < 24 * 24; ++i) // 3.3 mm apart: no contacts
    {
      const Vec<2> free(spacing * (0.5 + i % 24), spacing * (0.5 + i / 24));
      if ((free - centre).norm() > 8 * r)
        x.push_back(free);
    }
  ASSERT_EQ(x.size(), 400u);
  radius.assign(x.size(), r);
  IntegrationParameters ip;
  ip.time_step = 1e-6;
  LinearSpringDashpot::Parameters law;
  DemSystem<2, LinearSpringDashpot> gas(PeriodicCell<2>(L * Mat<2>::Identity()), x, radius, law, ip);
  gas.compute_forces();
  const auto d = gas.diagnostics();
  EXPECT_EQ(d.n_contacts, 12u);
  EXPECT_GT(d.mechanical_coordination, 3.0);
  EXPECT_EQ(d.n_network, 7u);
  EXPECT_TRUE(came_apart<2>(d));
}

TEST(Rve, JammedPackingsHaveNotComeApart)
{
  // dense packings at 100 kPa, above the d + 1 of Maxwell counting
  auto disks = dense_packing<2>(100, 1e5, 0.5, 7);
  disks.compute_forces();
  EXPECT_GT(disks.diagnostics().mechanical_coordination, 3.0);
  EXPECT_FALSE(came_apart<2>(disks.diagnostics()));
  auto spheres = dense_packing<3>(300, 1e5, 0.5, 8);
  spheres.compute_forces();
  EXPECT_GT(spheres.diagnostics().mechanical_coordination, 4.0);
  EXPECT_FALSE(came_apart<3>(spheres.diagnostics()));
}

TEST(Rve, TheExponentialMapGivesTheCellTheVolumeOfTheVolumetricStrain)
{
  // isochoric in tr eps, large: I + eps loses det eps = -0.0125 of the volume, exp(eps) none
  Mat<2> strain;
  strain << 0.1, 0.05, 0.05, -0.1;
  EXPECT_NEAR((deformation_for<2>(strain, false)).determinant(), 1.0 - 0.0125, 1e-15);
  EXPECT_NEAR((deformation_for<2>(strain, true)).determinant(), 1.0, 1e-14);
  Mat<3> e3;
  e3 << 0.02, 0.01, 0.0, 0.01, -0.03, 0.004, 0.0, 0.004, 0.05;
  EXPECT_NEAR(deformation_for<3>(e3, true).determinant(), std::exp(e3.trace()), 1e-14);
  EXPECT_LT((strain_of<3>(deformation_for<3>(e3, true), true) - e3).norm(), 1e-14);
  EXPECT_LT((strain_of<3>(deformation_for<3>(e3, false), false) - e3).norm(), 1e-16);
  // the same to first order: 1e-6 of strain gives F within 1e-12 of I + eps
  EXPECT_LT((deformation_for<3>(1e-6 * e3, true) - deformation_for<3>(1e-6 * e3, false)).norm(), 1e-14);

  auto          packing = dense_packing<2>(200, 1e5, 0.5, 51);
  RveParameters parameters;
  parameters.exponential_map = true;
  Rve<2, LinearSpringDashpot> rve(packing, parameters);
  const double                volume = rve.committed().rve_volume();
  Mat<2>                      shear;
  shear << 0.02, 0.01, 0.01, -0.02;
  ASSERT_NE(rve.apply_strain(shear).status, RveStatus::failed);
  rve.commit();
  EXPECT_NEAR(rve.committed().rve_volume() / volume, 1.0, 1e-13);
  EXPECT_LT((strain_of<2>(rve.committed().cell().deformation(), true) - shear).norm(), 1e-14);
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
  // A probe is the same drive on a copy of the committed state; the trial is left alone.
  const auto probed = rve.probe(strain);
  EXPECT_EQ(probed.stress, first.stress);
  EXPECT_NE(rve.probe(0.5 * strain).stress, first.stress);
  EXPECT_LT((rve.trial().cell().small_strain() - strain).norm(), 1e-15);
  rve.commit();
  EXPECT_LT((rve.committed_strain() - strain).norm(), 1e-15);
  // a further increment starts from the committed state
  const auto next = rve.apply_strain(2.0 * strain);
  ASSERT_NE(next.status, RveStatus::failed) << next.message;
  EXPECT_LT(next.stress(0, 0), first.stress(0, 0)); // more axial compression, more axial stress
  EXPECT_LT(first.stress(0, 0), packing.stress()(0, 0)); // compressed along x: more compressive than prepared
}

TEST(Rve, ContinuedTrialsDriveOnlyTheChangeSinceTheLastTrial)
{
  // continue_trials: a trial after a trial is that trial committed and driven on (bitwise), its loading
  // steps those of the change between them; a rollback or a failed trial restarts from the committed state.
  auto          packing = dense_packing<2>(200, 1e5, 0.5, 51);
  RveParameters rp;
  rp.loading_strain_rate = 2.0; // 1e-3 in 111 steps at dt = 4.5e-6
  RveParameters continued = rp;
  continued.continue_trials = true;
  Mat<2> first, second;
  first << -2e-3, 0.0, 0.0, 1e-3;
  second << -2.5e-3, 0.0, 0.0, 1.2e-3;

  Rve<2, LinearSpringDashpot> by_commits(packing, rp), by_trials(packing, continued), fresh(packing, rp);
  ASSERT_EQ(by_commits.apply_strain(first).status, RveStatus::converged);
  by_commits.commit();
  const auto stepwise = by_commits.apply_strain(second);
  ASSERT_EQ(stepwise.status, RveStatus::converged) << stepwise.message;
  ASSERT_EQ(by_trials.apply_strain(first).status, RveStatus::converged);
  const auto onwards = by_trials.apply_strain(second);
  EXPECT_EQ(onwards.stress, stepwise.stress);
  EXPECT_EQ(onwards.steps, stepwise.steps);
  EXPECT_GE(onwards.steps, 56u); // ceil(0.5e-3 / (2 1/s * 4.5e-6 s)) loading steps, then the relaxation
  const auto direct = fresh.apply_strain(second); // the default: every trial from the committed state
  ASSERT_EQ(direct.status, RveStatus::converged) << direct.message;
  EXPECT_NE(onwards.stress, direct.stress); // another strain path, another answer
  EXPECT_GE(direct.steps, 278u);            // ceil(2.5e-3 / (2 * 4.5e-6))
  Rve<2, LinearSpringDashpot> by_default(packing, rp);
  by_default.apply_strain(first);
  EXPECT_EQ(by_default.apply_strain(second).stress, direct.stress);

  by_trials.rollback(); // a cutback: the next trial starts from the committed state
  EXPECT_EQ(by_trials.apply_strain(second).stress, direct.stress);
  by_trials.commit();
  EXPECT_LT((by_trials.committed_strain() - second).norm(), 1e-15);

  auto                        small = dense_packing<2>(30, 1e5, 0.5, 52);
  Rve<2, LinearSpringDashpot> failing(small, continued), reference(small, rp);
  Mat<2>                      torn;
  torn << 0.0, 3.0, 3.0, 0.0; // fails (AFailedTrialIsReportedAndCannotBeCommitted)
  ASSERT_EQ(failing.apply_strain(torn).status, RveStatus::failed);
  EXPECT_EQ(failing.apply_strain(first).stress, reference.apply_strain(first).stress);
}

TEST(Rve, AFailedTrialIsReportedAndCannotBeCommitted)
{
  auto                        packing = dense_packing<2>(30, 1e5, 0.5, 52);
  Rve<2, LinearSpringDashpot> rve(packing, RveParameters{});
  Mat<2>                      strain;
  strain << 0.0, 3.0, 3.0, 0.0; // shears a 30-disk cell far beyond its perpendicular width
  const auto response = rve.apply_strain(strain);
  EXPECT_EQ(response.status, RveStatus::failed);
  // the cell grows too thin, or its overlaps (2.6 r* on the way) too stiff for the time step first
  EXPECT_TRUE(response.message.find("too thin") != std::string::npos ||
              response.message.find("too stiff for 'time step'") != std::string::npos)
    << response.message;
  EXPECT_TRUE(response.stress.allFinite());
  EXPECT_THROW(rve.commit(), SimulationError);
  rve.rollback();
  EXPECT_EQ(rve.committed_strain().norm(), 0.0);
}

namespace
{
  /// Small-strain response of a lattice RVE: the stress change per unit strain eps e_x (x) e_x.
  template <int dim>
  std::pair<double, double> uniaxial_moduli(const Packing<dim> &p, double kn, double kt, double thickness)
  {
    LinearSpringDashpot::Parameters law;
    law.kn = kn, law.kt = kt, law.friction = 10.0; // no sliding: the elastic constants of the network
    DemSystem<dim, LinearSpringDashpot> system(p.cell, p.x, p.radius, law, integration(1e-6, thickness));
    system.compute_forces();
    const Mat<dim>              sigma0 = system.stress();
    RveParameters               rp;
    rp.loading_steps = 200;
    Rve<dim, LinearSpringDashpot> rve(system, rp);
    Mat<dim>                      strain = Mat<dim>::Zero();
    const double                  eps    = 1e-6;
    strain(0, 0)                         = eps;
    const auto response                  = rve.apply_strain(strain);
    EXPECT_EQ(response.status, RveStatus::converged) << response.message;
    return {(response.stress(0, 0) - sigma0(0, 0)) / eps, (response.stress(1, 1) - sigma0(1, 1)) / eps};
  }
} // namespace

TEST(LatticeElasticity, HexagonalDisksMatchTheAffineNetworkModuli)
{
  // Hexagonal lattice of disks, spacing d, thickness t, contacts with k_n and a sticking k_t. Every
  // disk is a centre of symmetry, so the affine motion is in equilibrium (the torques of the six
  // tangential forces cancel for a symmetric strain) and, with V_p = sqrt(3)/2 d^2 t per disk and its
  // three contact directions theta = 0, 60, 120 deg,
  //   d sigma_ij = (d^2 / V_p) sum_c [k_n (n.eps.n) n_i n_j + k_t (t.eps.n) t_i n_j]
  // gives for eps = eps e_x (x) e_x (sum cos^4 = 9/8, sum sin^2 cos^2 = 3/8):
  //   C11 = (9 k_n + 3 k_t) / (4 sqrt(3) t),   C12 = 3 (k_n - k_t) / (4 sqrt(3) t).
  // The pre-stress (overlap 1e-4 d) adds relative corrections of that order.
  const double r = 1e-3, d = 2 * r * (1 - 5e-5), kn = 1e5, kt = 4e4, t = 2e-3;
  const int    nx = 6, ny = 6;
  Packing<2>   p;
  Mat<2>       H;
  H << nx * d, 0, 0, ny * d * std::sqrt(3.0) / 2;
  p.cell = PeriodicCell<2>(H);
  for (int row = 0; row < ny; ++row)
    for (int col = 0; col < nx; ++col)
      {
        p.x.push_back(Vec<2>((col + 0.5 * (row % 2) + 0.25) * d, (row + 0.5) * d * std::sqrt(3.0) / 2));
        p.radius.push_back(r);
      }
  const auto [c11, c12] = uniaxial_moduli<2>(p, kn, kt, t);
  EXPECT_NEAR(c11, (9 * kn + 3 * kt) / (4 * std::sqrt(3.0) * t), 1e-3 * c11);
  EXPECT_NEAR(c12, 3 * (kn - kt) / (4 * std::sqrt(3.0) * t), 1e-3 * c11);
  // The affine contact-stiffness tangent of the same lattice gives the same moduli (no fluctuations).
  LinearSpringDashpot::Parameters law;
  law.kn = kn, law.kt = kt, law.friction = 0.5;
  DemSystem<2, LinearSpringDashpot> lattice(p.cell, p.x, p.radius, law, integration(1e-6, t));
  lattice.compute_forces();
  const auto C = lattice.affine_stiffness();
  EXPECT_NEAR(C[0], (9 * kn + 3 * kt) / (4 * std::sqrt(3.0) * t), 1e-3 * c11);  // C_xxxx
  EXPECT_NEAR(C[3], 3 * (kn - kt) / (4 * std::sqrt(3.0) * t), 1e-3 * c11);      // C_xxyy
  EXPECT_NEAR(C[5], C[6], 1e-12 * c11);                                          // C_xyxy = C_xyyx
}

TEST(LatticeElasticity, FccSpheresMatchTheAffineNetworkModuli)
{
  // FCC lattice of spheres, nearest-neighbour distance d (cube edge a = sqrt(2) d, V_p = d^3/sqrt(2)),
  // six contact directions (1,+-1,0), (1,0,+-1), (0,1,+-1) / sqrt(2) per sphere, centrosymmetric:
  //   d sigma_ij = (d^2 / V_p) sum_c [k_n (n.eps.n) n_i n_j + k_t ((eps n)_i - (n.eps.n) n_i) n_j]
  // and for eps = eps e_x (x) e_x (sum n_x^4 = 1, sum n_x^2 = 2, sum n_x^2 n_y^2 = 1/2):
  //   C11 = sqrt(2) (k_n + k_t) / d,   C12 = (k_n - k_t) / (sqrt(2) d).
  const double r = 1e-3, d = 2 * r * (1 - 5e-5), kn = 1e5, kt = 4e4, a = std::sqrt(2.0) * d;
  const int    m = 3;
  Packing<3>   p;
  p.cell = PeriodicCell<3>(m * a * Mat<3>::Identity());
  const Vec<3> basis[4] = {Vec<3>(0, 0, 0), Vec<3>(0.5, 0.5, 0), Vec<3>(0.5, 0, 0.5), Vec<3>(0, 0.5, 0.5)};
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < m; ++k)
        for (const Vec<3> &b : basis)
          {
            p.x.push_back(a * (Vec<3>(i, j, k) + b + Vec<3>::Constant(0.25)));
            p.radius.push_back(r);
          }
  const auto [c11, c12] = uniaxial_moduli<3>(p, kn, kt, 1.0);
  EXPECT_NEAR(c11, std::sqrt(2.0) * (kn + kt) / d, 1e-3 * c11);
  EXPECT_NEAR(c12, (kn - kt) / (std::sqrt(2.0) * d), 1e-3 * c11);
  LinearSpringDashpot::Parameters law;
  law.kn = kn, law.kt = kt, law.friction = 0.5;
  DemSystem<3, LinearSpringDashpot> lattice(p.cell, p.x, p.radius, law, integration(1e-6));
  lattice.compute_forces();
  const auto C = lattice.affine_stiffness();
  EXPECT_NEAR(C[0], std::sqrt(2.0) * (kn + kt) / d, 1e-3 * c11);        // C_xxxx
  EXPECT_NEAR(C[4], (kn - kt) / (std::sqrt(2.0) * d), 1e-3 * c11);      // C_xxyy
}

namespace
{
  /// C_xxxx and C_xxyy of an RVE by central differences of its answers to +-h e_x (x) e_x.
  std::pair<double, double> probed_moduli(const Rve<2, LinearSpringDashpot> &rve, double h)
  {
    Mat<2> e = Mat<2>::Zero();
    e(0, 0)  = h;
    const auto plus = rve.probe(e), minus = rve.probe(-e);
    EXPECT_EQ(plus.status, RveStatus::converged) << plus.message;
    EXPECT_EQ(minus.status, RveStatus::converged) << minus.message;
    return {(plus.stress(0, 0) - minus.stress(0, 0)) / (2 * h), (plus.stress(1, 1) - minus.stress(1, 1)) / (2 * h)};
  }
} // namespace

TEST(LatticeElasticity, TheAnswerOfADampedLatticeIsItsStressAtRest)
{
  // The hexagonal lattice of HexagonalDisksMatchTheAffineNetworkModuli with its pre-stress: contact
  // force f0 = k_n (2r - L) on the spacing L. From sigma = -(1/V) sum f (x) l at F = I + eps, the
  // first-order change per contact is k_n L^2 (n.eps.n) n n + k_t L^2 (t.eps.n) t n - f0 L ((eps n) n
  // + n (eps n) - (n.eps.n) n n), and the volume adds -sigma0 tr eps (sigma0 = -3 f0 L / (2 V_p) I).
  // Summed over the three directions 0, 60, 120 deg (cos^4: 9/8, sin^2 cos^2: 3/8, cos^2: 3/2) with
  // V_p = sqrt(3)/2 L^2 t (derivation of this test, after the Love-Weber stress, paper eq. 11):
  //   C11 = (9 k_n + 3 k_t - 3 f0 / L) / (4 sqrt(3) t),  C12 = 3 (k_n - k_t + 5 f0 / L) / (4 sqrt(3) t),
  // and for eps_xy = eps_yx = e (sum sin^2 2theta / 2: 3/4, -cos 2theta sin^2 theta: 3/4)
  //   d sigma_xy / e = 2 C_xyxy = 3 (k_n + k_t - 3 f0 / L) / (2 sqrt(3) t) = C11 - C12 (isotropic).
  // The lattice moves affinely and its forces balance, so relaxation has nothing to do: with normal
  // damping the last driving step's dashpot forces (from L l) were in the answer, 2.7 % stiff at
  // 200 loading steps (issue 30). The answer is the stress at rest.
  const double r = 1e-3, L = 2 * r * (1 - 1e-3), kn = 1e6, kt = 0.5e6, t = 2e-3, f0 = kn * (2 * r - L);
  const double c11 = (9 * kn + 3 * kt - 3 * f0 / L) / (4 * std::sqrt(3.0) * t);
  const double c12 = 3 * (kn - kt + 5 * f0 / L) / (4 * std::sqrt(3.0) * t);
  const auto   p   = hexagonal_8(r, L);
  for (const double beta : {0.0, 0.2})
    {
      LinearSpringDashpot::Parameters law;
      law.kn = kn, law.kt = kt, law.friction = 0.5, law.damping_ratio = beta;
      DemSystem<2, LinearSpringDashpot> lattice(p.cell, p.x, p.radius, law, integration(1e-6, t));
      ASSERT_EQ(lattice.n_particles(), 8u);
      RveParameters rp;
      rp.loading_steps = 200;
      const Rve<2, LinearSpringDashpot> rve(lattice, rp);
      const auto [C11, C12] = probed_moduli(rve, 1e-6);
      EXPECT_NEAR(C11, c11, 1e-6 * c11) << "normal damping ratio " << beta;
      EXPECT_NEAR(C12, c12, 1e-6 * c11) << "normal damping ratio " << beta;
      Mat<2> shear = Mat<2>::Zero();
      shear(0, 1) = shear(1, 0) = 1e-6;
      const auto plus = rve.probe(shear), minus = rve.probe(-shear);
      const double two_c66 = 3 * (kn + kt - 3 * f0 / L) / (2 * std::sqrt(3.0) * t);
      EXPECT_NEAR((plus.stress(0, 1) - minus.stress(0, 1)) / 2e-6, two_c66, 1e-6 * c11) << "normal damping ratio " << beta;
      // The quasi-static criteria see the dashpots: the state the driving leaves (their share of the
      // contact stress 3.4e-4 here) is not at rest at a tolerance of 1e-4 until they have let go (one
      // check of the relaxation, 50 steps at the fixed cell).
      rp.unbalanced_tolerance = 1e-4;
      const Rve<2, LinearSpringDashpot> strict(lattice, rp);
      Mat<2> e = Mat<2>::Zero();
      e(0, 0)  = 1e-4;
      const auto a = strict.probe(e);
      EXPECT_LT(a.diagnostics.viscous_stress_ratio, rp.unbalanced_tolerance);
      if (beta > 0)
        {
          EXPECT_GT(a.steps, rp.loading_steps);
          auto driven = lattice; // the driving alone, without the relaxation
          for (unsigned k = 1; k <= rp.loading_steps; ++k)
            driven.step((Mat<2>::Identity() + (static_cast<double>(k) / rp.loading_steps) * e) * p.cell.matrix());
          driven.compute_forces();
          EXPECT_GT(driven.diagnostics().viscous_stress_ratio, rp.unbalanced_tolerance);
          EXPECT_LT(driven.diagnostics().unbalanced_force_ratio, rp.unbalanced_tolerance); // balanced all along
        }
      else
        EXPECT_EQ(a.steps, rp.loading_steps);
    }
}

TEST(Rve, ARandomPackingAnswersTheSameWhateverTheDampingRatio)
{
  // Driven by the same strain from the same state, the answers with and without normal dashpots
  // differ by the relaxation's tolerance only (unbalanced force ratio 1e-3 here).
  auto packing = dense_packing<2>(120, 1e5, 0.5, 11);
  RveParameters rp;
  rp.loading_steps           = 300;
  rp.unbalanced_tolerance    = 1e-3;
  rp.kinetic_ratio_tolerance = 1e-6;
  rp.max_relaxation_steps    = 200000;
  Mat<2> e;
  e << -2e-4, 5e-5, 5e-5, 1e-4;
  std::vector<Mat<2>> answers;
  for (const double beta : {0.0, 0.3})
    {
      auto law          = packing.law_parameters();
      law.damping_ratio = beta;
      packing.set_law_parameters(law);
      const Rve<2, LinearSpringDashpot> rve(packing, rp);
      const auto                        a = rve.probe(e);
      ASSERT_EQ(a.status, RveStatus::converged) << a.message;
      EXPECT_LT(a.diagnostics.viscous_stress_ratio, rp.unbalanced_tolerance);
      answers.push_back(a.stress);
    }
  const double p = -answers[0].trace() / 2;
  EXPECT_LT((answers[1] - answers[0]).norm(), 5 * rp.unbalanced_tolerance * p)
    << answers[0] << "\n vs\n" << answers[1];
}

TEST(Relaxation, TorquesCountInTheQuasiStaticCriteria)
{
  // Every disk of the hexagonal lattice turned by the same angle theta: each tangential spring holds
  // r (theta_i + theta_j) = 2 r theta, a disk's six tangential forces cancel (their directions sum to
  // zero) while their torques add to 12 k_t r^2 theta, and the stress gets an antisymmetric part
  // (sum t (x) n = 3 R_90). The forces balance exactly, the torques do not: the relaxation has to turn
  // the disks back, which the unbalanced-force ratio alone never asks for (issue 25, 2).
  const double r = 1e-3, L = 2 * r * (1 - 1e-3), t = 2e-3;
  const auto   p = hexagonal_8(r, L);
  LinearSpringDashpot::Parameters law;
  law.kn = 1e6, law.kt = 0.5e6, law.friction = 0.5;
  DemSystem<2, LinearSpringDashpot> lattice(p.cell, p.x, p.radius, law, integration(1e-6, t));
  lattice.set_local_damping(0.3);
  for (int k = 0; k < 20; ++k)
    {
      for (auto &w : lattice.particles().omega)
        w = 2.0; // rad/s: 4e-5 rad in 20 steps, far below sliding (mu f_n / k_t = 2 r 4e-3)
      lattice.step(p.cell.matrix());
    }
  lattice.zero_velocities();
  lattice.compute_forces();
  const auto spun = lattice.diagnostics();
  EXPECT_LT(spun.unbalanced_force_ratio, 1e-12);
  EXPECT_GT(spun.unbalanced_torque_ratio, 1e-2);
  EXPECT_GT(std::abs(spun.stress(0, 1) - spun.stress(1, 0)), 1e-2 * spun.pressure);
  const auto report = relax(lattice, 1e-3, 200000);
  EXPECT_TRUE(report.converged);
  EXPECT_GT(report.steps, 0u);
  lattice.compute_forces();
  const auto rested = lattice.diagnostics();
  EXPECT_LT(rested.unbalanced_torque_ratio, 1e-3);
  EXPECT_LT(std::abs(rested.stress(0, 1) - rested.stress(1, 0)), 1e-3 * spun.pressure);
  std::printf("spun lattice: torque ratio %.3g, antisymmetric stress %.3g of p; relaxed in %lu steps: %.3g, %.3g\n",
              spun.unbalanced_torque_ratio, std::abs(spun.stress(0, 1) - spun.stress(1, 0)) / spun.pressure,
              report.steps, rested.unbalanced_torque_ratio,
              std::abs(rested.stress(0, 1) - rested.stress(1, 0)) / spun.pressure);
}

namespace
{
  /// A frictional packing compacted to 100 kPa, sheared by gamma_xy = 2e-3 (anisotropic stress, loaded
  /// tangential springs) and relaxed at rest; its cell is the reference.
  template <int dim, class Law>
  DemSystem<dim, Law> sheared_packing(typename Law::Parameters law, double dt, uint64_t seed)
  {
    const double thickness = dim == 2 ? 2e-3 : 1.0;
    Packing<dim> gas       = lattice_gas<dim>(dim == 2 ? 100 : 80, 0.9e-3, 1.1e-3, dim == 2 ? 0.4 : 0.25, seed, thickness);
    IntegrationParameters ip = integration(dt, thickness);
    ip.local_damping         = 0.2;
    DemSystem<dim, Law> s(gas.cell, gas.x, gas.radius, law, ip);
    CompactionParameters cp;
    cp.target_pressure = 1e5;
    compress_isotropic(s, cp);
    s.zero_velocities();
    const Mat<dim> H0 = s.cell().matrix();
    for (int k = 1; k <= 2000; ++k)
      {
        Mat<dim> F = Mat<dim>::Identity();
        F(0, 1)    = 1e-6 * k;
        s.step(F * H0);
      }
    relax(s, 1e-4, 40000);
    s.zero_velocities();
    return s;
  }

  /// |sigma - Q sigma_0 Q^T| / |sigma_0| after turning the RVE rigidly by 40 degrees about the axis in n
  /// increments (apply_deformation, each driven and relaxed), sigma_0 the answer of a copy held at F = I
  /// for the same increments; and the largest sliding fraction seen (the springs must be loaded).
  template <int dim, class Law>
  double rotated_answer_error(const DemSystem<dim, Law> &packing, const Mat<dim> &W, int n)
  {
    RveParameters rp;
    rp.loading_steps = 400;
    Rve<dim, Law> turned(packing, rp), held(packing, rp);
    RveResponse<dim> a, b;
    for (int k = 1; k <= n; ++k)
      {
        const Mat<dim> Q = (W * (40.0 * M_PI / 180.0 * k / n)).exp();
        a = turned.apply_deformation(Q), b = held.apply_deformation(Mat<dim>::Identity());
        EXPECT_NE(a.status, RveStatus::failed) << a.message;
        turned.commit(), held.commit();
      }
    const Mat<dim> Q        = (W * (40.0 * M_PI / 180.0)).exp();
    const Mat<dim> expected = Q * b.stress * Q.transpose();
    std::size_t    springs  = 0; // tangential springs loaded at the end
    for (const auto &h : held.committed().histories())
      springs += squared_norm(h.ft) > 0.0;
    EXPECT_GT(springs, held.committed().n_touching() / 2);
    EXPECT_GT(std::abs(b.stress(0, 1)), 1e-3 * std::abs(b.stress.trace())) << "not anisotropic";
    return (a.stress - expected).norm() / expected.norm();
  }
} // namespace

TEST(Objectivity, ARigidlyTurnedRveAnswersTheTurnedStress)
{
  // issue 27, 2: a pre-stressed anisotropic RVE, linear and Hertz-Mindlin contacts with friction, turned by
  // 40 degrees in one increment and in 40 (F = Q, the cell driven along exp(W t)) with Cundall's damping
  // on, gives Q sigma Q^T. Measured: 6e-11-1e-10 in one increment (400 steps of 1.7e-3 rad), 2e-12 in 40;
  // 2-4e-7 with the damping in global axes, 1e-3 with first-order transport of the springs.
  Mat<2> W2;
  W2 << 0, -1, 1, 0;
  const Vec<3> axis = Vec<3>(1, 2, 2) / 3.0;
  Mat<3>       W3;
  W3 << 0, -axis[2], axis[1], axis[2], 0, -axis[0], -axis[1], axis[0], 0;
  LinearSpringDashpot::Parameters linear;
  linear.kn = 1e5, linear.kt = 5e4, linear.damping_ratio = 0.2, linear.friction = 0.5;
  HertzMindlin::Parameters hertz;
  hertz.youngs_modulus = 1e8, hertz.poisson_ratio = 0.25, hertz.damping_ratio = 0.2, hertz.friction = 0.5;
  const auto linear_2d = sheared_packing<2, LinearSpringDashpot>(linear, 4.5e-6, 3);
  const auto linear_3d = sheared_packing<3, LinearSpringDashpot>(linear, 4.5e-6, 4);
  const auto hertz_2d  = sheared_packing<2, HertzMindlin>(hertz, 2e-6, 5);
  const auto hertz_3d  = sheared_packing<3, HertzMindlin>(hertz, 2e-6, 6);
  for (const int n : {1, 40})
    {
      const double errors[] = {rotated_answer_error(linear_2d, W2, n), rotated_answer_error(linear_3d, W3, n),
                               rotated_answer_error(hertz_2d, W2, n), rotated_answer_error(hertz_3d, W3, n)};
      std::printf("  %d increments: linear 2D %.2e, 3D %.2e; Hertz-Mindlin 2D %.2e, 3D %.2e\n", n, errors[0],
                  errors[1], errors[2], errors[3]);
      for (const double e : errors)
        EXPECT_LT(e, 1e-9) << n << " increments";
    }
}
