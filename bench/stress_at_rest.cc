// fe2dem-study-stress-at-rest: C11 and C12 of the 8-disk hexagonal lattice of
// tests/micro/test_rve.cc (LatticeElasticity.TheAnswerOfADampedLatticeIsItsStressAtRest) against their
// closed form, by central differences of the stress after driving the cell to F = I +- h e_x (x) e_x in
// n loading steps and relaxing, for normal damping ratios 0 and 0.2: from the stress at rest
// (stress(), what an RVE answers with) and from the stress with the dashpots (boundary_stress(), what
// it answered before issue 30). One CSV row per (damping, loading steps) on stdout.
#include <fe2dem/micro/packing.h>

#include <cmath>
#include <cstdio>

using namespace fe2dem::micro;

int main()
{
  const double r = 1e-3, L = 2 * r * (1 - 1e-3), kn = 1e6, kt = 0.5e6, t = 2e-3, f0 = kn * (2 * r - L), h = 1e-6;
  // closed form with the pre-stress terms (derivation in tests/micro/test_rve.cc)
  const double c11 = (9 * kn + 3 * kt - 3 * f0 / L) / (4 * std::sqrt(3.0) * t);
  const double c12 = 3 * (kn - kt + 5 * f0 / L) / (4 * std::sqrt(3.0) * t);
  Mat<2>       H;
  H << 2 * L, 0, 0, 4 * L * std::sqrt(3.0) / 2;
  std::vector<Vec<2>> x;
  std::vector<double> radius;
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 2; ++col)
      {
        x.push_back(Vec<2>((col + 0.5 * (row % 2) + 0.25) * L, (row + 0.5) * L * std::sqrt(3.0) / 2));
        radius.push_back(r);
      }
  IntegrationParameters ip;
  ip.time_step = 1e-6, ip.density = 2650, ip.thickness = t;
  std::printf("damping_ratio,loading_steps,c11_error_at_rest,c12_error_at_rest,c11_error_with_dashpots,"
              "c12_error_with_dashpots\n");
  for (const double beta : {0.0, 0.2})
    for (const unsigned n : {25u, 50u, 100u, 200u, 500u, 1000u, 2000u, 5000u})
      {
        LinearSpringDashpot::Parameters law;
        law.kn = kn, law.kt = kt, law.friction = 0.5, law.damping_ratio = beta;
        const DemSystem<2, LinearSpringDashpot> lattice(PeriodicCell<2>(H), x, radius, law, ip);
        Mat<2> at_rest[2], with_dashpots[2];
        for (int side = 0; side < 2; ++side)
          {
            auto   s = lattice;
            Mat<2> F = Mat<2>::Identity();
            for (unsigned k = 1; k <= n; ++k)
              {
                F(0, 0) = 1 + (side ? -h : h) * k / n;
                s.step(F * H);
              }
            relax(s, 1e-2, 20000, 50, 1e-4);
            s.compute_forces();
            at_rest[side]       = s.stress();
            with_dashpots[side] = s.boundary_stress();
          }
        auto error = [&](const Mat<2> *sigma, int i, double exact) {
          return ((sigma[0](i, i) - sigma[1](i, i)) / (2 * h) - exact) / c11;
        };
        std::printf("%g,%u,%.3e,%.3e,%.3e,%.3e\n", beta, n, error(at_rest, 0, c11), error(at_rest, 1, c12),
                    error(with_dashpots, 0, c11), error(with_dashpots, 1, c12));
      }
}
