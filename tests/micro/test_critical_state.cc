// The critical state is a property of the material, not of the initial packing (Roscoe, Schofield &
// Wroth, Géotechnique 8 (1958) 22; Schofield & Wroth, Critical State Soil Mechanics, 1968): a dense and
// a loose packing of the same disks, sheared in drained biaxial compression at the same confinement,
// end at the same stress ratio, coordination and packing fraction, while the dense one peaks above it
// and dilates and the loose one contracts.
#include "test_helpers.h"

#include <fe2dem/micro/mixed_loading.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace fe2dem::micro;
using namespace fe2dem::micro::testing;

namespace
{
  template <int dim>
  using System = DemSystem<dim, LinearSpringDashpot>;

  struct Sample
  {
    double axial_strain, volumetric_strain, sin_phi, coordination, mechanical_coordination, packing_fraction;
  };

  /// Drained biaxial (2D) or triaxial (3D) compression along x at 1 /s (inertial number ~3e-4) with
  /// the lateral stresses held at -100 kPa, sampled every 1000 steps to the axial strain given.
  template <int dim>
  std::vector<Sample> biaxial(System<dim> &s, double final_strain)
  {
    const MixedLoading<dim> loading = MixedLoading<dim>::triaxial(-1.0, 1e5);
    ServoState<dim>         servo;
    const Mat<dim>          H0      = s.cell().matrix();
    const double          V0      = H0.determinant();
    std::vector<Sample>   samples;
    for (unsigned long k = 0;; ++k)
      {
        const Mat<dim> H = mixed_control_step(s, loading, servo);
        if (k % 1000 == 0)
          {
            const auto   d      = s.diagnostics();
            const double s1     = -d.stress(0, 0), s3 = -d.stress(1, 1);
            const double strain = -std::log(s.cell().matrix()(0, 0) / H0(0, 0));
            samples.push_back({strain, std::log(s.cell().matrix().determinant() / V0), (s1 - s3) / (s1 + s3),
                               d.coordination, d.mechanical_coordination, d.packing_fraction});
            if (strain >= final_strain)
              break;
          }
        s.advance(H);
      }
    return samples;
  }

  Sample mean_beyond(const std::vector<Sample> &v, double strain)
  {
    Sample m{0, 0, 0, 0, 0, 0};
    int    n = 0;
    for (const Sample &x : v)
      if (x.axial_strain >= strain)
        {
          m.axial_strain += x.axial_strain, m.volumetric_strain += x.volumetric_strain, m.sin_phi += x.sin_phi;
          m.coordination += x.coordination, m.packing_fraction += x.packing_fraction, ++n;
          m.mechanical_coordination += x.mechanical_coordination;
        }
    m.axial_strain /= n, m.volumetric_strain /= n, m.sin_phi /= n, m.coordination /= n, m.packing_fraction /= n;
    m.mechanical_coordination /= n;
    return m;
  }

  struct Result
  {
    double peak_deg = 0, critical_deg = 0, coordination = 0, mechanical_coordination = 0, packing_fraction = 0;
    double min_ev = 0, final_ev = 0;
  };

  /// Seed means of the peak and critical (mean beyond critical_from) states of n-particle packings.
  template <int dim>
  Result shear(double compaction_friction, const std::vector<uint64_t> &seeds, std::size_t n, double final_strain,
               double critical_from)
  {
    Result r;
    for (uint64_t seed : seeds)
      {
        System<dim>  s    = dense_packing<dim>(n, 1e5, 0.5, seed, false, 0.2, compaction_friction);
        const auto   v    = biaxial(s, final_strain);
        double       peak = 0, min_ev = 0;
        for (const Sample &x : v)
          peak = std::max(peak, x.sin_phi), min_ev = std::min(min_ev, x.volumetric_strain);
        const Sample cs = mean_beyond(v, critical_from);
        const double k  = seeds.size();
        r.peak_deg += std::asin(peak) * 180 / M_PI / k;
        r.critical_deg += std::asin(cs.sin_phi) * 180 / M_PI / k;
        r.coordination += cs.coordination / k;
        r.mechanical_coordination += cs.mechanical_coordination / k;
        r.packing_fraction += cs.packing_fraction / k;
        r.min_ev += min_ev / k;
        r.final_ev += v.back().volumetric_strain / k;
      }
    std::printf("%dD, compaction friction %.1f: peak phi %.1f deg, critical phi %.1f deg, Z %.3f, Z_m %.3f, "
                "packing fraction %.4f, volumetric strain min %.4f final %.4f\n",
                dim, compaction_friction, r.peak_deg, r.critical_deg, r.coordination, r.mechanical_coordination,
                r.packing_fraction, r.min_ev, r.final_ev);
    return r;
  }

  /// One critical state from both sides: the same stress ratio (within phi_tolerance), coordination and packing
  /// fraction (within pf_tolerance); the dense packing peaks well above it and dilates, the loose one contracts;
  /// Maxwell's count (Phil. Mag. 27 (1864) 294; van Hecke, J. Phys. Condens. Matter 22 (2010) 033101):
  /// a load-bearing network of frictional particles needs N_c d >= N_m d (d + 1) / 2 contact force
  /// components, Z_m >= d + 1; 2d is the count of frictionless particles, which friction makes unnecessary.
  template <int dim>
  void expect_one_critical_state(const Result &dense, const Result &loose, double phi_tolerance, double z_tolerance,
                                 double pf_tolerance, double dilation)
  {
    EXPECT_NEAR(dense.critical_deg, loose.critical_deg, phi_tolerance);
    EXPECT_NEAR(dense.coordination, loose.coordination, z_tolerance);
    EXPECT_NEAR(dense.packing_fraction, loose.packing_fraction, pf_tolerance);
    EXPECT_GT(dense.peak_deg, dense.critical_deg + 8.0);
    EXPECT_GT(dense.final_ev, dilation);
    EXPECT_LT(loose.min_ev, -0.005);
    EXPECT_LT(loose.final_ev, 0.5 * dense.final_ev);
    for (const Result *r : {&dense, &loose})
      {
        EXPECT_GT(r->mechanical_coordination, dim + 1.0);
        EXPECT_LT(r->mechanical_coordination, 2.0 * dim);
      }
  }
} // namespace

TEST(CriticalState, DenseAndLoosePackingsEndInTheSameState2D)
{
  // 400 disks, three seeds each, sheared to 60 % axial (log) strain; the critical state is the mean
  // beyond 30 %. Measured on 2026-12-17 (seeds 7-15, and 7-12 again with the old Verlet skins): dense
  // peak 24-31 deg, critical 15.96 deg (one seed's scatter 0.9 deg), Z 3.22, packing fraction 0.812-
  // 0.818, Z_m 3.45; loose critical 13.3 deg (scatter 1.75 deg), Z 3.20, packing fraction 0.815-0.828.
  // The dense packings stay 2.6 deg above and 0.004-0.010 below the loose ones (a band that still
  // dilates). Two runs of one packing whose round-off differs end 0.003 apart in packing fraction
  // (10 seeds). The tolerances are about three times the scatter of the difference of two 3-seed means
  // (1.1 deg, 0.0025), the angle's half the dense packings' peak-to-critical drop.
  const Result dense = shear<2>(0.0, {7, 8, 9}, 400, 0.6, 0.3), loose = shear<2>(0.5, {7, 8, 9}, 400, 0.6, 0.3);
  expect_one_critical_state<2>(dense, loose, 5.0, 0.1, 0.015, 0.02);
}

TEST(CriticalState, DenseAndLoosePackingsEndInTheSameState3D)
{
  // 500 spheres, drained triaxial, two seeds each, to 40 %; critical state beyond 25 %. Measured (seeds
  // 7-8): dense peak 30.9 deg, critical 19.1 deg, Z 4.57, Z_m 4.79, packing fraction 0.587, dilating 9 %;
  // loose 18.7 deg, 4.58, 4.78, 0.586, contracting 3 % before it dilates back to -1 %.
  const Result dense = shear<3>(0.0, {7, 8}, 500, 0.4, 0.25), loose = shear<3>(0.5, {7, 8}, 500, 0.4, 0.25);
  expect_one_critical_state<3>(dense, loose, 3.0, 0.15, 0.01, 0.03);
}
