// fe2dem-study-time-step (issue 29, part 1): where the explicit integration actually goes unstable, against
// the critical time step estimate that fe2dem refuses time steps by (DemSystem::critical_time_step,
// dt_c = 2/omega_max (sqrt(1 + beta^2) - beta), omega_max^2 = 2 Z/dim k/m_min). For 2D and 3D, linear
// and Hertz-Mindlin contacts, with rolling resistance and with viscous damping, dense and loose packings,
// under servo compaction (100 kPa to 1 MPa) and under fast constant-volume shear (10 % in 20000 steps):
// each case is prepared at a stable step, then run at dt = ratio x estimate with the check switched off
// (set_time_step_unchecked, said on stderr) until the engine reports it (runaway kinetic energy or a
// non-finite state) or the phase ends. The smallest unstable ratio is found by bisection in [0.1, 2]
// (to 4e-3). One CSV row per case on stdout; about 10 minutes for both dimensions on 2 cores.
// usage: fe2dem-study-time-step [--quick] [--dim 2|3] [--radii MIN,MAX]   (--quick: the first case only;
//        radii uniform in [MIN, MAX] m, 0.9e-3,1.1e-3 by default)
#include <fe2dem/micro/packing.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

using namespace fe2dem::micro;

namespace
{
  double r_min = 0.9e-3, r_max = 1.1e-3; // --radii MIN,MAX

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
    DemSystem<dim, Law> s(gas.cell, gas.x, gas.radius, law_of<Law>(c, c.loose ? 0.5 : 0.0), ip);
    s.compute_forces();
    // the gas's estimate takes a Hertz overlap of 1 % of a radius, below that of the compacted packing
    s.set_time_step_unchecked(0.3 * s.critical_time_step());
    CompactionParameters cp;
    cp.target_pressure = 1e5;
    compress_isotropic(s, cp);
    s.compute_forces();
    s.set_time_step_unchecked(0.5 * s.critical_time_step());
    s.set_law_parameters(law_of<Law>(c, 0.5));
    s.set_local_damping(0.0);
    s.zero_velocities();
    s.compute_forces();
    return s;
  }

  /// Whether the phase runs to its end at dt = ratio x estimate; what blew up otherwise.
  template <int dim, class Law>
  bool stable(DemSystem<dim, Law> s, const Case &c, double dt, std::string &what)
  {
    s.set_time_step_unchecked(dt);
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
    return true;
  }

  template <int dim, class Law>
  void study(const Case &c)
  {
    const DemSystem<dim, Law> s0       = prepared<dim, Law>(c);
    const double              estimate = s0.critical_time_step();
    std::string               what, first_failure;
    double                    lo = 0.1, hi = 2.0;
    if (!stable(s0, c, lo * estimate, what))
      hi = lo, first_failure = what;
    else if (stable(s0, c, hi * estimate, what))
      lo = hi;
    else
      {
        first_failure = what;
        while (hi - lo > 4e-3)
          {
            const double mid = 0.5 * (lo + hi);
            if (stable(s0, c, mid * estimate, what))
              lo = mid;
            else
              hi = mid, first_failure = what;
          }
      }
    for (char &ch : first_failure)
      if (ch == ',' || ch == '\n')
        ch = ';';
    std::printf("%dD,%s,%.4g,%.4f,%.4f,%.3f,\"%s\"\n", dim, c.name().c_str(), estimate, lo, hi,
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
    else if (std::strcmp(argv[k], "--dim") == 0 && k + 1 < argc)
      only = std::atoi(argv[++k]);
    else if (std::strcmp(argv[k], "--radii") == 0 && k + 1 < argc && std::sscanf(argv[k + 1], "%lf,%lf", &r_min, &r_max) == 2)
      ++k;
  std::fprintf(stderr, "fe2dem-study-time-step: the critical time step check is switched OFF for this study "
                       "(set_time_step_unchecked); no run of fe2dem does this\n");
  std::printf("dim,case,estimate_s,largest_stable_ratio,smallest_unstable_ratio,coordination,what_blew_up\n");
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
