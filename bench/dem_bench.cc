// fe2dem-bench-dem: the standard periodic RVE of ../shared/peers/README.md (radii uniform in
// [0.9, 1.1] mm, 2650 kg/m^3, gas at packing fraction 0.30, frictionless compaction to 100 kPa,
// then mu = 0.5 and isochoric simple shear L_xy = 2.2222 1/s with dt = 4.5 us), single thread.
// Only the shear loop is timed. --json prints one JSON object.
#include <fe2dem/micro/packing.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

using namespace fe2dem::micro;

namespace
{
  struct Options
  {
    int           dim   = 3;
    std::size_t   n     = 8000;
    unsigned long steps = 20000;
    int           tile  = 1;
    std::string   gas, dump;
    bool          json = false;
    double        skin = IntegrationParameters{}.skin_ratio;
    double        search_skin = 0; ///< 0: the default, at least the Verlet skin
    int           growth = 0; ///< with K > 1: N and its K^dim replicas stepped in turn in this process
    double        versus_skin = 0, versus_search_skin = 0; ///< > 0: the same shear with these skins, in turn
  };

  [[noreturn]] void usage(const char *why)
  {
    std::fprintf(stderr,
                 "fe2dem-bench-dem: %s\n"
                 "usage: fe2dem-bench-dem [--dim 2|3] [--n N] [--steps S] [--tile K] [--gas FILE] [--json]\n"
                 "  --tile K   compact N particles, then shear the K^dim periodic replicas (N K^dim particles)\n"
                 "  --gas FILE start from a peer gas file (../shared/peers/common/gen_init.py) instead\n"
                 "  --lammps-dump FILE  shear the peers' compacted LAMMPS state (no compaction)\n"
                 "  --skin S   Verlet skin over the smallest radius for the shear (default 0.03)\n"
                 "  --search-skin S  skin of the linked-cell search over the smallest radius (default 0.4)\n"
                 "  --growth K cost per particle-step of the K^dim replicas over that of N: both shear the same\n"
                 "             S steps in alternating slices of equal work, so that both see the same machine\n"
                 "  --versus-skin S,SS  the same shear with Verlet skin S and search skin SS, stepped in turn\n"
                 "             with the first in slices of 50 steps: the cost ratio of the two settings\n",
                 why);
    std::exit(2);
  }

  Options parse(int argc, char **argv)
  {
    Options o;
    for (int a = 1; a < argc; ++a)
      {
        const std::string arg = argv[a];
        auto value = [&]() -> std::string {
          if (a + 1 >= argc)
            usage(("missing value after " + arg).c_str());
          return argv[++a];
        };
        try
          {
            if (arg == "--dim")
              o.dim = std::stoi(value());
            else if (arg == "--n")
              o.n = std::stoul(value());
            else if (arg == "--steps")
              o.steps = std::stoul(value());
            else if (arg == "--tile")
              o.tile = std::stoi(value());
            else if (arg == "--gas")
              o.gas = value();
            else if (arg == "--lammps-dump")
              o.dump = value();
            else if (arg == "--skin")
              o.skin = std::stod(value());
            else if (arg == "--search-skin")
              o.search_skin = std::stod(value());
            else if (arg == "--versus-skin")
              {
                const std::string v     = value();
                const auto        comma = v.find(',');
                o.versus_skin           = std::stod(v.substr(0, comma));
                o.versus_search_skin    = comma == std::string::npos ? o.versus_skin : std::stod(v.substr(comma + 1));
              }
            else if (arg == "--growth")
              o.growth = std::stoi(value());
            else if (arg == "--json")
              o.json = true;
            else if (arg == "--help" || arg == "-h")
              usage("help");
            else
              usage(("unknown option " + arg).c_str());
          }
        catch (const std::logic_error &)
          {
            usage(("bad value for " + arg).c_str());
          }
      }
    if (o.dim != 2 && o.dim != 3)
      usage("--dim must be 2 or 3");
    if (o.n < 2 || o.tile < 1 || o.steps < 1 || o.growth < 0 || o.growth == 1)
      usage("--n >= 2, --tile >= 1, --steps >= 1, --growth >= 2");
    if (o.growth > 0 && o.tile > 1)
      usage("--growth K tiles the packing itself: no --tile with it");
    if (o.versus_skin > 0 && o.growth > 0)
      usage("--versus-skin and --growth are two different comparisons");
    return o;
  }

  double seconds_since(std::chrono::steady_clock::time_point t0)
  {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  /// --versus-skin: systems a and b shear the same S steps in turn, 50 steps each, so that each pair of
  /// slices sees the same machine; their time ratio is the speed of b's skins over a's.
  template <int dim, class Path>
  int versus(const Options &o, DemSystem<dim, LinearSpringDashpot> a, DemSystem<dim, LinearSpringDashpot> b,
             const Path &path)
  {
    using Clock                   = std::chrono::steady_clock;
    const auto              H0    = a.cell().matrix();
    constexpr unsigned long slice = 50;
    double                  t_a = 0.0, t_b = 0.0, contacts = 0.0;
    std::vector<double>     ratios;
    for (unsigned long k0 = 0; k0 < o.steps; k0 += slice)
      {
        const unsigned long k1 = std::min(o.steps, k0 + slice);
        auto                t0 = Clock::now();
        for (unsigned long k = k0 + 1; k <= k1; ++k)
          a.step(path(k) * H0), contacts += a.n_touching();
        const double dt_a = seconds_since(t0);
        t0                = Clock::now();
        for (unsigned long k = k0 + 1; k <= k1; ++k)
          b.step(path(k) * H0);
        const double dt_b = seconds_since(t0);
        t_a += dt_a, t_b += dt_b;
        ratios.push_back(dt_a / dt_b);
      }
    std::sort(ratios.begin(), ratios.end());
    auto quantile = [&](double q) { return ratios[static_cast<std::size_t>(q * (ratios.size() - 1) + 0.5)]; };
    a.compute_forces(), b.compute_forces();
    const double sa = a.diagnostics().stress(0, 1), sb = b.diagnostics().stress(0, 1);
    std::printf("{\"dim\": %d, \"n_particles\": %zu, \"n_steps\": %lu, \"slices\": %zu, "
                "\"ns_per_contact_step_a\": %.2f, \"ns_per_contact_step_b\": %.2f, \"speedup\": %.4f, "
                "\"speedup_slice_median\": %.4f, \"speedup_slice_q1\": %.4f, \"speedup_slice_q3\": %.4f, "
                "\"pairs_a\": %zu, \"pairs_b\": %zu, \"rebuilds_a\": %lu, \"rebuilds_b\": %lu, "
                "\"refilters_a\": %lu, \"refilters_b\": %lu, \"sigma_xy_a\": %.4f, \"sigma_xy_b\": %.4f}\n",
                dim, a.n_particles(), o.steps, ratios.size(), 1e9 * t_a / contacts, 1e9 * t_b / contacts, t_a / t_b,
                quantile(0.5), quantile(0.25), quantile(0.75), a.pairs().size(), b.pairs().size(), a.n_rebuilds(),
                b.n_rebuilds(), a.n_refilters(), b.n_refilters(), sa, sb);
    return 0;
  }

  /// --growth: the large system shears its S steps in slices of 10; after each slice the small one runs
  /// as many particle-steps, along the same S-step path (restarted from a copy of its start whenever
  /// it reaches the end), so that each slice pair sees the same machine: its time ratio is the growth.
  template <int dim, class Path>
  int growth(const Options &o, DemSystem<dim, LinearSpringDashpot> small, DemSystem<dim, LinearSpringDashpot> large,
             const Path &path)
  {
    using System                 = DemSystem<dim, LinearSpringDashpot>;
    using Clock                  = std::chrono::steady_clock;
    const System       start     = small;
    const auto         H0_small  = small.cell().matrix(), H0_large = large.cell().matrix();
    const unsigned long per_step = large.n_particles() / small.n_particles(); // small steps per large step
    constexpr unsigned long slice = 10;
    unsigned long       k_small = 0, restarts = 0;
    double              t_small = 0.0, t_large = 0.0;
    std::vector<double> ratios;
    for (unsigned long k0 = 0; k0 < o.steps; k0 += slice)
      {
        const unsigned long k1 = std::min(o.steps, k0 + slice);
        const auto          t0 = Clock::now();
        for (unsigned long k = k0 + 1; k <= k1; ++k)
          large.step(path(k) * H0_large);
        const double dt_large = seconds_since(t0);
        double       dt_small = 0.0;
        for (unsigned long left = (k1 - k0) * per_step; left > 0;)
          {
            if (k_small == o.steps) // copying is not timed
              small = start, k_small = 0, ++restarts;
            const unsigned long run = std::min(left, o.steps - k_small);
            const auto          t1  = Clock::now();
            for (unsigned long m = 0; m < run; ++m)
              small.step(path(++k_small) * H0_small);
            dt_small += seconds_since(t1);
            left -= run;
          }
        t_large += dt_large, t_small += dt_small;
        ratios.push_back(dt_large / dt_small); // equal particle-steps
      }
    std::sort(ratios.begin(), ratios.end());
    auto quantile = [&](double q) { return ratios[static_cast<std::size_t>(q * (ratios.size() - 1) + 0.5)]; };
    const double particle_steps = static_cast<double>(large.n_particles()) * o.steps;
    const double ns_small = 1e9 * t_small / particle_steps, ns_large = 1e9 * t_large / particle_steps;
    large.compute_forces();
    const double sigma_xy = large.diagnostics().stress(0, 1);
    if (o.json)
      std::printf("{\"dim\": %d, \"n_small\": %zu, \"n_large\": %zu, \"n_steps\": %lu, \"slices\": %zu, "
                  "\"small_restarts\": %lu, \"ns_per_particle_step_small\": %.2f, "
                  "\"ns_per_particle_step_large\": %.2f, \"growth\": %.4f, \"growth_slice_median\": %.4f, "
                  "\"growth_slice_q1\": %.4f, \"growth_slice_q3\": %.4f, \"sigma_xy_large\": %.2f}\n",
                  dim, small.n_particles(), large.n_particles(), o.steps, ratios.size(), restarts,
                  ns_small, ns_large, t_large / t_small, quantile(0.5), quantile(0.25), quantile(0.75), sigma_xy);
    else
      std::printf("growth: N = %zu %.1f ns, N = %zu %.1f ns per particle-step: %.3f (median over %zu slices "
                  "%.3f, quartiles %.3f-%.3f); large sigma_xy = %.1f Pa after %lu steps\n",
                  small.n_particles(), ns_small, large.n_particles(), ns_large, t_large / t_small, ratios.size(),
                  quantile(0.5), quantile(0.25), quantile(0.75), sigma_xy, o.steps);
    return 0;
  }

  template <int dim>
  int run(const Options &o)
  {
    using System             = DemSystem<dim, LinearSpringDashpot>;
    const double r_min       = 0.9e-3, r_max = 1.1e-3, density = 2650.0, dt = 4.5e-6;
    const double thickness   = dim == 2 ? 2.0e-3 : 1.0; // 2D: disks as cylinders one diameter thick
    LinearSpringDashpot::Parameters law;
    law.kn = 1e5, law.kt = 5e4, law.friction = 0.0;
    // c_n = 0.2775 N s/m for two 1 mm spheres, as LAMMPS' gamma_n = 5e4 1/s in the peer scripts
    law.damping_ratio = 0.186;
    IntegrationParameters integration;
    integration.time_step = dt, integration.density = density, integration.thickness = thickness;
    integration.local_damping = 0.2; // compaction only
    // The peers' dt = 4.5 us is above fe2dem's estimate of the compacted packing (4.1 us: the limit of the
    // leapfrog is about 4.7 us, doc/results/2026-12-24-time-step.md): the systems are built at a checked
    // step and then run the peers' step with the checks off, as the peers do, to compare at equal steps.
    IntegrationParameters build_integration = integration;
    build_integration.time_step             = 1e-7;

    Packing<dim> gas;
    if (!o.gas.empty() && o.dump.empty())
      {
        if constexpr (dim == 3)
          gas = read_peer_gas(o.gas);
      }
    else if (o.dump.empty())
      gas = lattice_gas<dim>(o.n, r_min, r_max, 0.30, 12345, thickness);

    const auto       t_prep = std::chrono::steady_clock::now();
    CompactionReport rep;
    Packing<dim>     dense;
    if constexpr (dim == 3)
      if (!o.dump.empty())
        dense = read_lammps_dump(o.dump);
    if (dense.x.empty())
      {
        System               compact(gas.cell, gas.x, gas.radius, law, build_integration);
        compact.set_time_step_unchecked(dt);
        CompactionParameters cp;
        cp.target_pressure = 1e5;
        rep                = compress_isotropic(compact, cp);
        compact.zero_velocities();
        relax(compact, 1e-3, 2000);
        dense.cell   = PeriodicCell<dim>(compact.cell().matrix());
        dense.x      = compact.particles().x;
        dense.radius = compact.particles().radius;
      }
    if (o.tile > 1)
      dense = tile(dense, o.tile);
    integration.local_damping = 0.0;
    integration.skin_ratio    = o.skin;
    integration.search_skin_ratio =
      o.search_skin > 0.0 ? o.search_skin : std::max(IntegrationParameters{}.search_skin_ratio, o.skin);
    law.friction              = 0.5;
    auto sheared = [&](const Packing<dim> &packing) {
      IntegrationParameters at_build = integration;
      at_build.time_step             = build_integration.time_step;
      System system(packing.cell, packing.x, packing.radius, law, at_build);
      system.set_time_step_unchecked(dt);
      system.step(system.cell().matrix()); // settle one step so that contacts are counted
      return system;
    };
    // isochoric simple shear: H(t) = (I + gamma_dot t e_x (x) e_y) H0, evaluated from the path
    const double gamma_dot = 0.2 / (20000 * dt);
    auto         path      = [&](unsigned long k) {
      Mat<dim> F = Mat<dim>::Identity();
      F(0, 1)    = gamma_dot * dt * k;
      return F;
    };
    if (o.growth > 1)
      return growth(o, sheared(dense), sheared(tile(dense, o.growth)), path);
    if (o.versus_skin > 0)
      {
        System a = sheared(dense);
        integration.skin_ratio        = o.versus_skin;
        integration.search_skin_ratio = std::max(o.versus_skin, o.versus_search_skin);
        return versus(o, std::move(a), sheared(dense), path);
      }

    System       shear        = sheared(dense);
    const double prep_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_prep).count();

    const Mat<dim> H0       = shear.cell().matrix();
    double         contacts = 0.0;
    const auto     t0       = std::chrono::steady_clock::now();
    for (unsigned long k = 1; k <= o.steps; ++k)
      {
        shear.step(path(k) * H0);
        contacts += shear.n_touching();
      }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    shear.compute_forces();
    const auto d = shear.diagnostics();
    contacts /= o.steps;
    // what the running check (the network's estimate at each new Verlet list) would add to the shear
    const auto   t_check  = std::chrono::steady_clock::now();
    double       estimate = 0.0;
    for (int k = 0; k < 20; ++k)
      estimate += shear.network_critical_time_step() / 20;
    const unsigned long n_lists  = shear.n_rebuilds() + shear.n_refilters();
    const unsigned long n_checks = std::min(n_lists, o.steps / System::running_check_interval);
    const double check_share = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_check).count() / 20 *
                               static_cast<double>(n_checks) / wall;
    const double n = static_cast<double>(shear.n_particles());
    if (o.json)
      std::printf("{\"dim\": %d, \"n_particles\": %zu, \"n_steps\": %lu, \"n_contacts_mean\": %.1f, "
                  "\"wall_seconds\": %.4f, \"particle_steps_per_second\": %.4e, "
                  "\"contact_steps_per_second\": %.4e, \"ns_per_contact_step\": %.2f, "
                  "\"compaction_steps\": %lu, \"compaction_converged\": %s, \"packing_fraction_compacted\": %.4f, "
                  "\"coordination_compacted\": %.3f, \"pressure_compacted\": %.1f, \"shear_strain\": %.4f, "
                  "\"sigma_xy\": %.2f, \"pressure\": %.1f, \"coordination\": %.3f, \"n_rebuilds\": %lu, \"n_refilters\": %lu, "
                  "\"preparation_seconds\": %.2f, \"n_pairs\": %zu, \"critical_time_step_estimate\": %.4g, "
                  "\"running_check_share\": %.4f}\n",
                  dim, shear.n_particles(), o.steps, contacts, wall, n * o.steps / wall, contacts * o.steps / wall,
                  1e9 * wall / (contacts * o.steps), rep.steps, rep.converged ? "true" : "false",
                  rep.packing_fraction, rep.coordination, rep.pressure, gamma_dot * dt * o.steps,
                  d.stress(0, 1), d.pressure, d.coordination, shear.n_rebuilds(), shear.n_refilters(), prep_seconds,
                  shear.pairs().size(), estimate, check_share);
    else
      {
        std::printf("compaction: %lu steps (%s), phi = %.4f, Z = %.3f, p = %.1f Pa\n", rep.steps,
                    rep.converged ? "converged" : "NOT converged", rep.packing_fraction, rep.coordination, rep.pressure);
        std::printf("shear: N = %zu, %lu steps, mean contacts %.1f, %.3f s, %.3e particle-steps/s, "
                    "%.3e contact-steps/s (%.1f ns per contact-step)\n",
                    shear.n_particles(), o.steps, contacts, wall, n * o.steps / wall, contacts * o.steps / wall,
                    1e9 * wall / (contacts * o.steps));
        std::printf("end: gamma = %.4f, sigma_xy = %.1f Pa, p = %.1f Pa, Z = %.3f, rebuilds %lu\n",
                    gamma_dot * dt * o.steps, d.stress(0, 1), d.pressure, d.coordination, shear.n_rebuilds());
        std::printf("time step %.3g s (checks off, as the peers), fe2dem's estimate %.4g s; the running check "
                    "would cost %.2f %% of the shear (%lu checks, %lu Verlet lists)\n",
                    dt, estimate, 100 * check_share, n_checks, n_lists);
      }
    return 0;
  }
} // namespace

int main(int argc, char **argv)
{
  const Options o = parse(argc, argv);
  try
    {
      if ((!o.gas.empty() || !o.dump.empty()) && o.dim != 3)
        usage("--gas and --lammps-dump files are 3D");
      return o.dim == 2 ? run<2>(o) : run<3>(o);
    }
  catch (const std::exception &e)
    {
      std::fprintf(stderr, "fe2dem-bench-dem: error: %s\n", e.what());
      return 1;
    }
}
