// fe2dem-study-time-step (issue 29, part 1): where the explicit integration actually goes unstable, against
// the critical time step estimate fe2dem checks time steps by (DemSystem::critical_time_step: the network's
// estimate from each particle's own contacts) and against the exact limit of the leapfrog linearized at
// the state (a dense eigenvalue problem here). For 2D and 3D, linear and Hertz-Mindlin contacts, with
// rolling resistance and with viscous damping, dense and loose packings, under servo compaction (100 kPa
// to 1 MPa) and under fast constant-volume shear (10 % in 20000 steps): each case is prepared at a stable
// step, then run at dt = ratio x estimate with the check at the start switched off
// (set_time_step_unchecked, said on stderr). Bisected in ratio (to 4e-3): where the running check stops
// the run (the network's estimate at each new Verlet list), and, every check off, where the run goes
// unstable: the engine's runaway or non-finite report, or energy created (the balance's residual above
// 5 % of the energy supplied). One CSV row per case on stdout; about 20 minutes for both dimensions on
// 2 cores.
// usage: fe2dem-study-time-step [--quick] [--scan] [--dim 2|3] [--radii MIN,MAX]   (--quick: the first case
//        only; --scan: energy created against the ratio, 0.5-2, no bisection; radii uniform in [MIN, MAX] m,
//        0.9e-3,1.1e-3 by default)
#include <fe2dem/micro/packing.h>
#include <fe2dem/micro/time_step_limit.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

using namespace fe2dem::micro;

namespace
{
  double r_min = 0.9e-3, r_max = 1.1e-3; // --radii MIN,MAX
  bool   residual_scan = false; // --scan

  struct Case
  {
    bool        hertz = false, rolling = false, viscous = false, loose = false, shear = false;
    std::string name() const
    {
      return std::string(hertz ? "hertz" : "linear") + (rolling ? "+rolling" : "") + (viscous ? "+viscous" : "") +
             (loose ? " loose" : " dense") + (shear ? " fast shear" : " compaction");
    }
  };

  template <class Law>
  typename Law::Parameters law_of(const Case &c, double mu)
  {
    typename Law::Parameters p;
    if constexpr (std::is_same_v<Law, HertzMindlin>)
      p.youngs_modulus = 1e8, p.poisson_ratio = 0.25;
    else
      p.kn = 1e5, p.kt = 5e4;
    p.friction      = mu;
    p.damping_ratio = c.viscous ? 0.3 : 0.0;
    if (c.rolling)
      p.rolling.mu_r = 0.1;
    return p;
  }

  /// The prepared packing at 100 kPa (dense: frictionless compaction; loose: mu = 0.5), at rest.
  template <int dim, class Law>
  DemSystem<dim, Law> prepared(const Case &c)
  {
    const double thickness = dim == 2 ? 2e-3 : 1.0;
    const Packing<dim> gas = lattice_gas<dim>(dim == 2 ? 200 : 150, r_min, r_max, r_max > 2 * r_min ? (dim == 2 ? 0.16 : 0.05) : (dim == 2 ? 0.4 : 0.25), 7, thickness);
    IntegrationParameters ip;
    ip.time_step = 1e-7, ip.density = 2650, ip.thickness = thickness, ip.local_damping = 0.2;
    ip.track_energy = true;
    DemSystem<dim, Law> s(gas.cell, gas.x, gas.radius, law_of<Law>(c, c.loose ? 0.5 : 0.0), ip);
    s.compute_forces();
    // the gas's estimate takes a Hertz overlap of 1 % of a radius, below that of the compacted packing
    s.set_time_step_unchecked(0.3 * s.critical_time_step());
    CompactionParameters cp;
    cp.target_pressure = 1e5;
    compress_isotropic(s, cp);
    s.compute_forces();
    s.set_time_step_unchecked(0.2 * s.critical_time_step()); // friction lowers the estimate
    s.set_law_parameters(law_of<Law>(c, 0.5));
    s.set_local_damping(0.0);
    s.zero_velocities();
    s.compute_forces();
    return s;
  }

  /// Whether the phase runs to its end at dt; what blew up otherwise: the engine's report (runaway kinetic
  /// energy, a non-finite state, or with running_check its stop on the network's estimate), or energy
  /// created: the balance's residual above 5 % of the energy supplied (stable runs: 1e-3).
  template <int dim, class Law>
  bool stable(DemSystem<dim, Law> &s, const Case &c, double dt, std::string &what, bool running_check = false)
  {
    s.set_time_step_unchecked(dt, running_check);
    s.reset_energy_balance();
    try
      {
        if (c.shear) // constant-volume shear to gamma = 0.1 in 20000 steps: an inertial number
          {          // I = gamma_dot d sqrt(rho / p) of 0.1-0.4 (fast) over the ratios that matter
            const unsigned long n    = 20000;
            const double        rate = 0.1 / (n * dt);
            const Mat<dim>      H0   = s.cell().matrix();
            for (unsigned long k = 1; k <= n; ++k)
              {
                Mat<dim> F = Mat<dim>::Identity();
                F(0, 1)    = rate * dt * k;
                s.step(F * H0);
              }
          }
        else // servo compaction to 1 MPa
          {
            CompactionParameters cp;
            cp.target_pressure = 1e6, cp.max_steps = 20000;
            compress_isotropic(s, cp);
          }
      }
    catch (const std::exception &e)
      {
        what = e.what();
        return false;
      }
    const EnergyBalance e        = s.energy_balance();
    const double        supplied = e.initial + std::abs(e.boundary_work);
    if (std::abs(e.residual()) > 0.05 * supplied)
      {
        what = "energy created: the balance's residual is " + std::to_string(-e.residual() / supplied) +
               " times the energy supplied at step " + std::to_string(s.step_count());
        return false;
      }
    return true;
  }

  /// The smallest ratio in [lo, hi] at which unstable_at(ratio) holds, by bisection to 4e-3 (hi: none).
  template <class F>
  std::pair<double, double> bisect(double lo, double hi, F &&unstable_at)
  {
    if (unstable_at(lo))
      return {lo, lo};
    if (!unstable_at(hi))
      return {hi, hi};
    while (hi - lo > 4e-3)
      {
        const double mid = 0.5 * (lo + hi);
        (unstable_at(mid) ? hi : lo) = mid;
      }
    return {lo, hi};
  }

  template <int dim, class Law>
  void study(const Case &c)
  {
    const DemSystem<dim, Law> s0       = prepared<dim, Law>(c);
    const double              estimate = s0.critical_time_step();
    if (residual_scan) // energy created and kinetic energy against dt, check off
      {
        for (double r = 0.5; r < 2.0; r += 0.05)
          {
            DemSystem<dim, Law> s = s0;
            std::string         what;
            stable(s, c, r * estimate, what);
            const EnergyBalance e        = s.energy_balance();
            const double        supplied = e.initial + std::abs(e.boundary_work);
            std::printf("%dD,%s,%.4f,%.4f,%.6g,%.6g,\"%s\"\n", dim, c.name().c_str(), r, r * estimate / linearized_critical_time_step(s0),
                        -e.residual() / supplied, s.kinetic_energy() / supplied, what.substr(0, 60).c_str());
          }
        return;
      }
    // where the engine stops the run on the network's estimate (running check on, no check at the start)
    std::string guard_what, what, first_failure;
    const auto  guard = bisect(0.1, 1.2, [&](double ratio) {
      DemSystem<dim, Law> s = s0;
      return !stable(s, c, ratio * estimate, guard_what, true) && guard_what.find("too stiff") != std::string::npos;
    });
    // where the run goes unstable (every check off)
    const auto limit = bisect(0.1, 2.0, [&](double ratio) {
      DemSystem<dim, Law> s = s0;
      const bool          unstable = !stable(s, c, ratio * estimate, what);
      if (unstable)
        first_failure = what;
      return unstable;
    });
    for (char &ch : first_failure)
      if (ch == ',' || ch == '\n' || ch == '"')
        ch = ';';
    std::printf("%dD,%s,%.4g,%.4g,%.4g,%.4f,%.4f,%.4f,%.3f,\"%s\"\n", dim, c.name().c_str(), estimate,
                s0.prospective_critical_time_step(), linearized_critical_time_step(s0), guard.second, limit.first, limit.second,
                2.0 * s0.n_touching() / s0.n_particles(), first_failure.substr(0, 160).c_str());
    std::fflush(stdout);
  }
} // namespace

int main(int argc, char **argv)
{
  bool quick = false;
  int  only  = 0;
  for (int k = 1; k < argc; ++k)
    if (std::strcmp(argv[k], "--quick") == 0)
      quick = true;
    else if (std::strcmp(argv[k], "--scan") == 0)
      residual_scan = true;
    else if (std::strcmp(argv[k], "--dim") == 0 && k + 1 < argc)
      only = std::atoi(argv[++k]);
    else if (std::strcmp(argv[k], "--radii") == 0 && k + 1 < argc && std::sscanf(argv[k + 1], "%lf,%lf", &r_min, &r_max) == 2)
      ++k;
  std::fprintf(stderr, "fe2dem-study-time-step: the critical time step check is switched OFF for this study "
                       "(set_time_step_unchecked); no run of fe2dem does this\n");
  if (residual_scan)
    std::printf("dim,case,ratio,dt_over_linearized_limit,energy_created_over_supplied,kinetic_over_supplied,what\n");
  else
    std::printf("dim,case,estimate_s,prospective_s,linearized_limit_s,running_check_ratio,largest_stable_ratio,"
                "smallest_unstable_ratio,coordination,what_blew_up\n");
  for (const bool shear : {false, true})
    for (const bool loose : {false, true})
      for (const bool hertz : {false, true})
        for (int extra = 0; extra < 3; ++extra)
          {
            const Case c{hertz, extra == 1, extra == 2, loose, shear};
            if (only != 3)
              hertz ? study<2, HertzMindlin>(c) : study<2, LinearSpringDashpot>(c);
            if (only != 2)
              hertz ? study<3, HertzMindlin>(c) : study<3, LinearSpringDashpot>(c);
            if (quick)
              return 0;
          }
}
