// Shared set-ups for the micro/ tests.
#pragma once

#include <fe2dem/micro/packing.h>

#include <cmath>
#include <vector>

namespace fe2dem::micro::testing
{
  /// Two spheres (disks) of radius r on the x axis, centre distance d, in a large periodic cell.
  template <int dim>
  Packing<dim> pair(double r, double d, double cell_edge = 0.05)
  {
    Packing<dim> p;
    p.cell = PeriodicCell<dim>(cell_edge * Mat<dim>::Identity());
    Vec<dim> a = Vec<dim>::Constant(0.5 * cell_edge), b = a;
    a[0] -= 0.5 * d, b[0] += 0.5 * d;
    p.x      = {a, b};
    p.radius = {r, r};
    return p;
  }

  /// 8 disks of radius r on a hexagonal lattice of spacing L (2 columns, 4 rows, periodic).
  inline Packing<2> hexagonal_8(double r, double L)
  {
    Packing<2> p;
    Mat<2>     H;
    H << 2 * L, 0, 0, 4 * L * std::sqrt(3.0) / 2;
    p.cell = PeriodicCell<2>(H);
    for (int row = 0; row < 4; ++row)
      for (int col = 0; col < 2; ++col)
        {
          p.x.push_back(Vec<2>((col + 0.5 * (row % 2) + 0.25) * L, (row + 0.5) * L * std::sqrt(3.0) / 2));
          p.radius.push_back(r);
        }
    return p;
  }

  inline IntegrationParameters integration(double dt, double thickness = 1.0)
  {
    IntegrationParameters ip;
    ip.time_step = dt, ip.density = 2650.0, ip.thickness = thickness;
    return ip;
  }

  /// A packing (radii 0.9-1.1 mm) compacted to the pressure by the servo and relaxed, then returned
  /// with friction set to mu. Frictionless compaction (the default) gives the densest packing, a
  /// frictional one a looser.
  template <int dim>
  DemSystem<dim, LinearSpringDashpot> dense_packing(std::size_t n, double pressure, double mu, uint64_t seed,
                                                    bool energy = false, double local_damping = 0.2,
                                                    double compaction_friction = 0.0)
  {
    const double thickness = dim == 2 ? 2e-3 : 1.0;
    Packing<dim> gas       = lattice_gas<dim>(n, 0.9e-3, 1.1e-3, dim == 2 ? 0.4 : 0.3, seed, thickness);
    LinearSpringDashpot::Parameters law;
    law.kn = 1e5, law.kt = 5e4, law.damping_ratio = 0.2, law.friction = compaction_friction;
    // 3D: below 0.9 x the network's estimate of the compacted packing (4.4e-6 s with these dashpots)
    IntegrationParameters ip = integration(dim == 2 ? 4.5e-6 : 3.5e-6, thickness);
    ip.local_damping         = 0.2;
    ip.track_energy          = energy;
    DemSystem<dim, LinearSpringDashpot> system(gas.cell, gas.x, gas.radius, law, ip);
    CompactionParameters                cp;
    cp.target_pressure = pressure;
    compress_isotropic(system, cp);
    system.zero_velocities();
    relax(system, 1e-3, 4000);
    law.friction = mu;
    system.set_law_parameters(law);
    system.set_local_damping(local_damping);
    system.cell().reset_reference(system.cell().matrix());
    system.reset_energy_balance();
    return system;
  }
} // namespace fe2dem::micro::testing
