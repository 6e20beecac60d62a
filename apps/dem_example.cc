// fe2dem-dem-example OUTPUT_DIR: the periodic DEM RVE in a nutshell (2D, 400 disks of radius
// 0.9-1.1 mm, 2650 kg/m^3, thickness 2 mm; linear contacts k_n = 1e5 N/m, k_t = 5e4 N/m).
//   1. frictionless isotropic compaction of a gas to p = 100 kPa by servo control of the cell,
//   2. friction mu = 0.5, isochoric simple shear to gamma = 0.2 (H(t) = (I + gamma(t) e_x (x) e_y) H0).
// Writes OUTPUT_DIR/shear.csv (one row per 200 steps) and OUTPUT_DIR/summary.txt. About 10 s.
#include <fe2dem/micro/output.h>
#include <fe2dem/micro/packing.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

using namespace fe2dem::micro;

int main(int argc, char **argv)
{
  if (argc != 2)
    {
      std::fprintf(stderr, "usage: fe2dem-dem-example OUTPUT_DIR\n");
      return 2;
    }
  const std::string out = argv[1];
  try
    {
      const auto start = std::chrono::steady_clock::now();
      create_directories(out);
      const double thickness = 2e-3;
      Packing<2>   gas       = lattice_gas<2>(400, 0.9e-3, 1.1e-3, 0.4, 2026, thickness);
      LinearSpringDashpot::Parameters law;
      law.kn = 1e5, law.kt = 5e4, law.damping_ratio = 0.2, law.friction = 0.0;
      IntegrationParameters ip;
      ip.time_step = 4.5e-6, ip.density = 2650, ip.thickness = thickness, ip.local_damping = 0.2;
      ip.track_energy = true;
      DemSystem<2, LinearSpringDashpot> rve(gas.cell, gas.x, gas.radius, law, ip);

      std::printf("compaction: 400 disks to 100 kPa ...\n");
      CompactionParameters   cp;
      const CompactionReport rep = compress_isotropic(rve, cp);
      std::printf("  %lu steps, p = %.1f kPa, phi = %.4f, Z = %.3f, unbalanced = %.2e%s\n", rep.steps,
                  rep.pressure / 1e3, rep.packing_fraction, rep.coordination, rep.unbalanced,
                  rep.converged ? "" : " (step cap reached)");

      rve.zero_velocities();
      law.friction = 0.5;
      rve.set_law_parameters(law);
      rve.set_local_damping(0.1);
      rve.cell().reset_reference(rve.cell().matrix());
      rve.reset_energy_balance();

      const unsigned long n_steps = 40000;
      const double        gamma_end = 0.2;
      const Mat<2>        H0 = rve.cell().matrix();
      std::ostringstream  csv;
      csv << "# fe2dem-dem-example: isochoric simple shear of a 2D periodic RVE; stress tension positive, Pa;\n"
             "# p = -tr(sigma)/2, q = sigma_1 - sigma_2 (principal difference)\n"
             "step,time,gamma,sxx,syy,sxy,syx,p,q,Z,Zm,phi,unbalanced,kinetic_energy,sliding_fraction,"
             "boundary_work,elastic,friction,damping,energy_residual\n";
      std::printf("shear: mu = 0.5, gamma to %.2f in %lu steps ...\n", gamma_end, n_steps);
      for (unsigned long k = 1; k <= n_steps; ++k)
        {
          Mat<2> F = Mat<2>::Identity();
          F(0, 1)  = gamma_end * k / n_steps;
          rve.step(F * H0);
          if (k % 200 == 0)
            {
              rve.compute_forces();
              const auto   d = rve.diagnostics();
              const auto   e = rve.energy_balance();
              const auto  &s = d.stress;
              const double q = std::sqrt((s(0, 0) - s(1, 1)) * (s(0, 0) - s(1, 1)) +
                                         (s(0, 1) + s(1, 0)) * (s(0, 1) + s(1, 0)));
              char row[512];
              std::snprintf(row, sizeof row,
                            "%lu,%.6e,%.6f,%.6e,%.6e,%.6e,%.6e,%.6e,%.6e,%.4f,%.4f,%.5f,%.4e,%.4e,%.4f,%.6e,%.6e,"
                            "%.6e,%.6e,%.3e\n",
                            k, rve.time(), F(0, 1), s(0, 0), s(1, 1), s(0, 1), s(1, 0), d.pressure, q,
                            d.coordination, d.mechanical_coordination, d.packing_fraction,
                            d.unbalanced_force_ratio, d.kinetic_energy,
                            d.n_contacts ? double(d.n_sliding) / d.n_contacts : 0.0, e.boundary_work, e.elastic,
                            e.friction, e.dashpot + e.local_damping, e.residual());
              csv << row;
              if (k % 8000 == 0)
                std::printf("  gamma = %.3f  sxy = %7.1f kPa  p = %7.1f kPa  Z = %.2f\n", F(0, 1), s(0, 1) / 1e3,
                            d.pressure / 1e3, d.coordination);
            }
        }
      write_file_atomically(out + "/shear.csv", csv.str());
      const auto   e       = rve.energy_balance();
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::ostringstream summary;
      summary << "compaction steps " << rep.steps << "\npacking fraction " << rep.packing_fraction
              << "\ncoordination " << rep.coordination << "\nshear steps " << n_steps << "\nboundary work "
              << e.boundary_work << " J\nenergy residual " << e.residual() << " J ("
              << 100.0 * std::abs(e.residual()) / e.boundary_work << "% of the work)\nwall time " << seconds
              << " s\n";
      write_file_atomically(out + "/summary.txt", summary.str());
      std::printf("energy balance: work %.4e J, residual %.2f%%; %.1f s\n", e.boundary_work,
                  100.0 * std::abs(e.residual()) / e.boundary_work, seconds);
      return 0;
    }
  catch (const std::exception &e)
    {
      std::fprintf(stderr, "fe2dem-dem-example: error: %s\n", e.what());
      return 1;
    }
}
