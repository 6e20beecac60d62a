// The registry of fe2dem-rve's loading programs (micro/loading_program.h): names, errors, and what each
// program's drive gives the cell.
#include "test_helpers.h"

#include <fe2dem/micro/loading_program.h>

#include <gtest/gtest.h>

using namespace fe2dem::micro;
using namespace fe2dem::micro::testing;

TEST(LoadingPrograms, RegistryNamesEveryProgramAndRejectsOthers)
{
  EXPECT_EQ(loading_program_names(), "none|isotropic compression|triaxial|simple shear|constant volume shear|strain path|"
            "deformation path|velocity gradient|rotation");
  EXPECT_NE(loading_program_descriptions().find("constant volume shear: isochoric"), std::string::npos);
  EXPECT_TRUE(with_loading_program("strain path", [](auto p) { return decltype(p)::increments; }));
  try
    {
      with_loading_program("pure shear", [](auto) { return 0; });
      FAIL() << "no error for an unknown program";
    }
  catch (const InputError &e)
    {
      EXPECT_NE(std::string(e.what()).find("unknown loading program 'pure shear': allowed none|"), std::string::npos)
        << e.what();
    }
}

TEST(LoadingPrograms, StepCountsFollowTheTargetStrainAndTheCap)
{
  LoadingSettings s;
  s.strain_rate = 2.0, s.target_strain = 0.01, s.max_steps = 100000;
  EXPECT_EQ(programs::Triaxial::n_steps(s, 1e-6), 5000u); // 0.01 / (2 1e-6)
  EXPECT_EQ(programs::IsotropicCompression::n_steps(s, 1e-6), 20000u);
  s.max_steps = 300;
  EXPECT_EQ(programs::IsotropicCompression::n_steps(s, 1e-6), 300u);
  EXPECT_EQ(programs::None::n_steps(s, 1e-6), 0u);
}

TEST(LoadingPrograms, ConstantVolumeShearPrescribesTheIsochoricPathFromItsStart)
{
  // H(k) = (I + gamma_dot k dt e_x (x) e_y) H0: evaluated from the path, det H = det H0.
  auto            system = dense_packing<2>(60, 1e5, 0.5, 3);
  const Mat<2>    H0     = system.cell().matrix();
  LoadingSettings s;
  s.strain_rate = 3.0;
  auto drive    = programs::ConstantVolumeShear::drive<2, LinearSpringDashpot>(s, H0);
  for (unsigned long k = 1; k <= 50; ++k)
    {
      const Mat<2> H = drive(system, k);
      Mat<2>       F = Mat<2>::Identity();
      F(0, 1)        = 3.0 * system.time_step() * k;
      EXPECT_EQ(H, F * H0) << "step " << k;
      EXPECT_NEAR(H.determinant(), H0.determinant(), 1e-14 * H0.determinant());
      system.advance(H);
    }
}

TEST(LoadingPrograms, TriaxialHoldsTheConfinementWhileCompressing)
{
  // The servo program of the registry on a dense 2D packing: axial strain at the rate, lateral stress at
  // the confining pressure within the servo's lag (mixed control is tested in test_mixed_loading.cc).
  auto            system = dense_packing<2>(100, 1e5, 0.5, 5);
  const Mat<2>    H0     = system.cell().matrix();
  LoadingSettings s;
  s.confining_pressure = 1e5, s.strain_rate = 1.0;
  auto drive = programs::Triaxial::drive<2, LinearSpringDashpot>(s, H0);
  const unsigned long n = 2000;
  for (unsigned long k = 1; k <= n; ++k)
    system.advance(drive(system, k));
  system.compute_forces();
  const double axial = system.cell().matrix()(0, 0) / H0(0, 0) - 1.0;
  EXPECT_NEAR(axial, -1.0 * n * system.time_step(), 0.05 * n * system.time_step());
  EXPECT_NEAR(system.boundary_stress()(1, 1), -1e5, 0.05e5); // what the servo controls
}

TEST(LoadingPrograms, TriaxialWithFreeShearRelievesTheShearStress)
{
  // A packing sheared first (sigma_xy of about 20 % of p), then compressed slowly within its elastic range:
  // with free shear the servo takes sigma_xy to zero by shearing the cell back; without it the cell keeps
  // its shear and most of the shear stress.
  for (bool free_shear : {false, true})
    {
      auto         system = dense_packing<2>(100, 1e5, 0.5, 5);
      const Mat<2> H0     = system.cell().matrix();
      Mat<2>       F      = Mat<2>::Identity();
      for (int k = 1; k <= 200; ++k)
        F(0, 1) = 1e-5 * k, system.advance(F * H0);
      system.compute_forces();
      const double shear_before = system.boundary_stress()(0, 1);
      ASSERT_GT(std::abs(shear_before), 0.05e5) << "the pre-shear did not load the packing";
      const Mat<2>    H1 = system.cell().matrix();
      LoadingSettings s;
      s.confining_pressure = 1e5, s.strain_rate = 0.2, s.free_shear = free_shear;
      auto drive = programs::Triaxial::drive<2, LinearSpringDashpot>(s, H1);
      double mean_shear = 0.0; // over the last 500 steps
      for (unsigned long k = 1; k <= 1500; ++k)
        {
          system.advance(drive(system, k));
          if (k > 1000)
            system.compute_forces(), mean_shear += system.boundary_stress()(0, 1) / 500;
        }
      const Mat<2> F1 = system.cell().matrix() * H1.inverse();
      if (free_shear)
        {
          EXPECT_LT(std::abs(mean_shear), 0.1 * std::abs(shear_before));
          EXPECT_GT(std::abs(F1(0, 1) + F1(1, 0)), 1e-4); // the cell sheared back
        }
      else
        {
          EXPECT_GT(std::abs(mean_shear), 0.5 * std::abs(shear_before));
          EXPECT_NEAR(F1(0, 1) + F1(1, 0), 0.0, 1e-15);
        }
      EXPECT_NEAR(system.boundary_stress()(1, 1), -1e5, 0.05e5);
    }
}
