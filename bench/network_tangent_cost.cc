// fe2dem-bench-network-tangent: the cost of the relaxed network tangent (micro/network_tangent.h)
// against one finite-difference probe of the same RVE, 2D and 3D, 100 to 1600 particles (issue 25).
// Each packing is compacted to 100 kPa (frictionless, then mu = 0.5) and relaxed; a probe is what the
// pool pays per strain direction: a copy of the committed state driven to h = 1e-3 in 1000 loading
// steps and relaxed to the FE2 examples' tolerances (unbalanced 1e-3, kinetic 1e-5). A tangent costs
// dim (dim + 1) / 2 probes forward, twice that central. One CSV row per case on stdout; times are the
// smallest of 3.
#include <fe2dem/micro/network_tangent.h>
#include <fe2dem/micro/packing.h>
#include <fe2dem/micro/rve.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>

using namespace fe2dem::micro;

namespace
{
  template <class F>
  double seconds(F &&f)
  {
    double best = 1e300;
    for (int k = 0; k < 3; ++k)
      {
        const auto start = std::chrono::steady_clock::now();
        f();
        best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      }
    return best;
  }

  template <int dim>
  void measure(std::size_t n)
  {
    const double thickness = dim == 2 ? 2e-3 : 1.0;
    Packing<dim> gas       = lattice_gas<dim>(n, 0.9e-3, 1.1e-3, dim == 2 ? 0.4 : 0.3, 1, thickness);
    LinearSpringDashpot::Parameters law;
    law.kn = 1e5, law.kt = 5e4, law.damping_ratio = 0.2, law.friction = 0.0;
    IntegrationParameters ip;
    ip.time_step = 4.5e-6, ip.density = 2650, ip.thickness = thickness, ip.local_damping = 0.2;
    DemSystem<dim, LinearSpringDashpot> system(gas.cell, gas.x, gas.radius, law, ip);
    CompactionParameters                cp;
    cp.target_pressure = 1e5;
    compress_isotropic(system, cp);
    law.friction = 0.5;
    system.set_law_parameters(law);
    system.set_local_damping(0.1);
    relax(system, 1e-3, 20000);
    system.zero_velocities();
    system.cell().reset_reference(system.cell().matrix());
    RveParameters rp;
    rp.loading_steps = 1000, rp.unbalanced_tolerance = 1e-3, rp.kinetic_ratio_tolerance = 1e-5;
    const Rve<dim, LinearSpringDashpot> rve(system, rp);
    Mat<dim> e = Mat<dim>::Zero();
    e(0, 0)    = 1e-3;
    unsigned long probe_steps = 0;
    const double  probe = seconds([&] { probe_steps = rve.probe(e).steps; });
    NetworkTangent<dim> nt;
    const double        tangent = seconds([&] {
      auto s = rve.committed();
      nt     = network_tangent(s);
    });
    if (!nt.ok)
      std::fprintf(stderr, "network tangent failed: %s\n", nt.failure.c_str()), std::exit(1);
    const int directions = dim * (dim + 1) / 2;
    std::printf("%d,%zu,%zu,%zu,%lu,%.4g,%.4g,%.3g,%.3g\n", dim, n, nt.n_contacts, nt.n_dofs, probe_steps, probe,
                tangent, tangent / probe, tangent / (directions * probe));
    std::fflush(stdout);
  }
} // namespace

int main()
{
  std::printf("dim,particles,contacts,dofs,probe_dem_steps,probe_seconds,network_tangent_seconds,"
              "tangent_per_probe,tangent_per_forward_fd_tangent\n");
  for (std::size_t n : {100, 400, 1600})
    measure<2>(n);
  for (std::size_t n : {100, 400, 1600})
    measure<3>(n);
}
