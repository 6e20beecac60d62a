// fe2dem-study-probe-size (issue 29, part 4): the finite-difference tangent of a frictional RVE near its
// peak against the probe size h = 1e-8 .. 1e-1. A 2D packing of 400 disks (mu = 0.5, 100 kPa) is driven
// along eps = (-e, 0.45 e) in increments, as the FE2 coupling drives it, to e = 2 % (near its peak); there
// the central differences of relaxed answers (Rve::probe, eps +- h in each Mandel direction, the pool's
// settings: 1000 loading steps, unbalanced force ratio 1e-3, kinetic/elastic 1e-5) are compared with the
// relaxed tangent of the contact network (network_tangent.h, exact for an infinitesimal elastic probe),
// and each probe counts the contacts it opened or closed. One CSV row per h on stdout; about 3 seconds.
#include <fe2dem/micro/network_tangent.h>
#include <fe2dem/micro/packing.h>
#include <fe2dem/micro/rve.h>

#include <cmath>
#include <cstdio>
#include <set>
#include <utility>

using namespace fe2dem::micro;

namespace
{
  using Pairs = std::set<std::pair<uint32_t, uint32_t>>;

  /// The touching pairs of a state, by particle id (indices change with re-sorting).
  Pairs contacts_of(DemSystem<2, LinearSpringDashpot> s)
  {
    Pairs       touching;
    const auto &p  = s.particles();
    const auto &pl = s.pairs();
    for (std::size_t c = 0; c < pl.i.size(); ++c) // the Verlet rows hold every touching pair
      {
        const auto i = pl.i[c], j = pl.j[c];
        if (s.cell().minimum_image(p.s[j] - p.s[i]).norm() < p.radius[i] + p.radius[j])
          touching.insert(std::minmax(p.id[i], p.id[j]));
      }
    return touching;
  }
} // namespace

int main()
{
  const double thickness = 2e-3;
  Packing<2>   gas       = lattice_gas<2>(400, 0.9e-3, 1.1e-3, 0.4, 1, thickness);
  LinearSpringDashpot::Parameters law;
  law.kn = 1e5, law.kt = 5e4, law.damping_ratio = 0.2, law.friction = 0.0;
  IntegrationParameters ip;
  ip.time_step = 4.5e-6, ip.density = 2650, ip.thickness = thickness, ip.local_damping = 0.2;
  DemSystem<2, LinearSpringDashpot> s(gas.cell, gas.x, gas.radius, law, ip);
  CompactionParameters cp;
  cp.target_pressure = 1e5;
  compress_isotropic(s, cp);
  s.zero_velocities();
  law.friction = 0.5;
  s.set_law_parameters(law);
  s.set_local_damping(0.1);
  RveParameters rp;
  rp.loading_steps = 1000, rp.unbalanced_tolerance = 1e-3, rp.kinetic_ratio_tolerance = 1e-5;
  Rve<2, LinearSpringDashpot> rve(s, rp);
  Mat<2> eps = Mat<2>::Zero();
  for (int k = 1; k <= 20; ++k)
    {
      eps(0, 0) = -1e-3 * k, eps(1, 1) = 0.45e-3 * k;
      const auto r = rve.apply_strain(eps);
      rve.commit();
      if (k % 5 == 0)
        std::fprintf(stderr, "e = %.3f: q/p = %.3f, Z = %.2f\n", 1e-3 * k,
                     deviatoric_q<2>(r.stress) / r.diagnostics.pressure, r.diagnostics.coordination);
    }
  DemSystem<2, LinearSpringDashpot> at_peak = rve.committed();
  const auto                        network = network_tangent(at_peak);
  if (!network.ok)
    {
      std::fprintf(stderr, "no network tangent: %s\n", network.failure.c_str());
      return 1;
    }
  const auto C_ref = strain_tangent<2>(network.relaxed, at_peak.cell().deformation());
  auto       index = [](int a, int b, int c, int d) { return ((a * 2 + b) * 2 + c) * 2 + d; };
  double     scale = 0;
  for (const double c : C_ref)
    scale = std::max(scale, std::abs(c));
  std::printf("h,tangent_error,contacts_opened_or_closed,dem_steps\n");
  const std::pair<int, int> directions[] = {{0, 0}, {1, 1}, {0, 1}};
  const auto                base_contacts = contacts_of(at_peak);
  for (const double h : {1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1})
    {
      double        error = 0;
      std::size_t   changed = 0;
      unsigned long steps = 0;
      for (const auto &[c, d] : directions)
        {
          Mat<2> e = Mat<2>::Zero();
          e(c, d) = e(d, c) = h;
          const auto plus = rve.probe(eps + e), minus = rve.probe(eps - e);
          steps += plus.steps + minus.steps;
          for (int a = 0; a < 2; ++a)
            for (int b = 0; b < 2; ++b)
              {
                const double fd = 0.25 * ((plus.stress(a, b) + plus.stress(b, a)) - (minus.stress(a, b) + minus.stress(b, a))) /
                                  h / (c == d ? 1.0 : 2.0);
                error = std::max(error, std::abs(fd - C_ref[index(a, b, c, d)]) / scale);
              }
          for (const double sign : {1.0, -1.0})
            {
              Rve<2, LinearSpringDashpot> probe_rve = rve; // the probe again, its state kept
              probe_rve.apply_strain(eps + sign * e);
              const auto after = contacts_of(probe_rve.trial());
              for (const auto &p : after)
                changed += !base_contacts.count(p);
              for (const auto &p : base_contacts)
                changed += !after.count(p);
            }
        }
      std::printf("%g,%.4e,%zu,%lu\n", h, error, changed, steps);
      std::fflush(stdout);
    }
}
