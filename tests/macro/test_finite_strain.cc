// Finite-strain kinematics of the macro solver (Finite element/kinematics = finite strain, issue 27,
// part 3), on real deal.II components at 1 rank and (macro.mpi2) 2 ranks, with the compressible
// neo-Hookean material: homogeneous deformations exact on distorted meshes, a rigid rotation of a
// pre-stressed specimen that adds no stress, quadratic Newton convergence (material and follower
// pressure tangents), the small-strain solution as the load goes to zero, F-bar against locking, bad
// combinations named.
#include <fe2dem/coupling/analytic_materials.h>
#include <fe2dem/macro/parameters.h>
#include <fe2dem/macro/quasistatic_solver.h>

#include "macro_test_helpers.h"

#include <deal.II/base/parameter_handler.h>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <iomanip>
#include <fstream>
#include <map>
#include <tuple>
#include <sstream>

using namespace fe2dem;

namespace
{
  constexpr double young = 1e7, poisson = 0.3;

  macro::Parameters parse_case(const std::string &text) { return fe2dem::testing::parse_prm(text); }

  std::string folder()
  {
    const auto *info = ::testing::UnitTest::GetInstance()->current_test_info();
    return "macro-test-output/" + std::string(info->test_suite_name()) + "." + info->name();
  }

  /// A distorted box with Dirichlet data on every side (one expression list for all), neo-Hookean.
  std::string box_case(int dim, const std::string &u, const std::string &kinematics, double end_time, double step,
                       const std::string &model = "neo-hookean")
  {
    std::ostringstream s;
    s << "set dimension = " << dim << "\n"
      << "subsection Geometry\n set type = box\n set subdivisions = " << (dim == 2 ? "3, 2" : "2, 2, 2")
      << "\n set upper corner = 2, 1, 1\n set global refinements = " << (dim == 2 ? 1 : 0)
      << "\n set distortion = 0.25\nend\n"
      << "subsection Finite element\n set kinematics = " << kinematics << "\nend\n"
      << "subsection Boundary conditions\n";
    for (int b = 0; b < 2 * dim; ++b)
      s << " subsection Boundary " << b + 1 << "\n  set boundary id = " << b << "\n  set type = displacement\n"
        << "  set function = " << u << "\n end\n";
    s << "end\n"
      << "subsection Time\n set end time = " << end_time << "\n set initial step = " << step
      << "\n set maximum step = " << step << "\nend\n"
      << "subsection Newton\n set residual tolerance = 1e-12\n set displacement tolerance = 1e-12\nend\n"
      << "subsection Material\n set model = " << model << "\n set Young's modulus = " << young
      << "\n set Poisson's ratio = " << poisson << "\nend\n"
      << "subsection Verification\n set exact displacement = " << u << "\nend\n"
      << "subsection Output\n set folder = " << folder() << "\n set fields = false\n set print newton iterations = false\nend\n";
    return s.str();
  }

  /// The displacement (F - I) X of a homogeneous F(t), as FunctionParser expressions.
  std::string homogeneous_displacement(const std::vector<std::string> &F, int dim)
  {
    const char *X[] = {"x", "y", "z"};
    std::string u;
    for (int i = 0; i < dim; ++i)
      {
        if (i > 0)
          u += "; ";
        for (int j = 0; j < dim; ++j)
          u += (j > 0 ? " + (" : "(") + F[i * dim + j] + (i == j ? " - 1)*" : ")*") + X[j];
      }
    return u;
  }

  template <int dim>
  Eigen::Matrix<double, dim, dim> neo_hookean_cauchy(const Eigen::Matrix<double, dim, dim> &F)
  {
    coupling::NeoHookeanMaterial<dim> m(young, poisson);
    coupling::Tensor2<dim>             P;
    m.first_piola(F, P, nullptr);
    return coupling::to_matrix<dim>(P) * F.transpose() / F.determinant();
  }

  /// The best order estimate log(r_k+1 / r_k) / log(r_k / r_k-1) of a step's residuals above round-off.
  double newton_order(const std::vector<double> &r)
  {
    double order = 0;
    for (std::size_t k = 1; k + 1 < r.size(); ++k)
      if (r[k + 1] > 1e-13 * r[0] && r[k + 1] < r[k] && r[k] < r[k - 1])
        order = std::max(order, std::log(r[k + 1] / r[k]) / std::log(r[k] / r[k - 1]));
    return order;
  }

  template <int dim>
  void expect_uniform_stress(const macro::RunSummary &s, const Eigen::Matrix<double, dim, dim> &sigma, double tolerance,
                             const std::string &what)
  {
    const double scale = sigma.norm();
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j)
        {
          EXPECT_NEAR(s.min_stress[i * dim + j], sigma(i, j), tolerance * scale) << what << " " << i << j;
          EXPECT_NEAR(s.max_stress[i * dim + j], sigma(i, j), tolerance * scale) << what << " " << i << j;
        }
  }

  template <int dim>
  void check_homogeneous_deformation(bool mean_dilatation)
  {
    // F = I + t (F1 - I): 30 % stretch, 20 % compression, shear; exact for Q1 on any mesh.
    const std::vector<std::string> F =
      dim == 2 ? std::vector<std::string>{"1 + 0.3*t", "0.2*t", "-0.1*t", "1 - 0.2*t"}
               : std::vector<std::string>{"1 + 0.3*t", "0.2*t", "0", "-0.1*t", "1 - 0.2*t", "0.1*t", "0.05*t", "0", "1 + 0.1*t"};
    auto p = parse_case(box_case(dim, homogeneous_displacement(F, dim), "finite strain", 1, 0.5));
    p.linear_solver.relative_tolerance = 1e-14;
    p.discretization.mean_dilatation   = mean_dilatation; // F-bar = F for a homogeneous F
    auto       material = p.material.create<dim>(MPI_COMM_WORLD);
    const auto summary  = macro::run_quasistatic<dim>(p, *material, MPI_COMM_WORLD);
    ASSERT_TRUE(summary.completed) << summary.message;
    EXPECT_LT(summary.error_l2 / summary.exact_l2_norm, 1e-11);
    Eigen::Matrix<double, dim, dim> F1;
    if constexpr (dim == 2)
      F1 << 1.3, 0.2, -0.1, 0.8;
    else
      F1 << 1.3, 0.2, 0, -0.1, 0.8, 0.1, 0.05, 0, 1.1;
    expect_uniform_stress<dim>(summary, neo_hookean_cauchy<dim>(F1), 1e-10, "Cauchy stress");
  }
} // namespace

TEST(FiniteStrain, AHomogeneousDeformationIsExactIn2D) { check_homogeneous_deformation<2>(false); }
TEST(FiniteStrain, AHomogeneousDeformationIsExactIn3D) { check_homogeneous_deformation<3>(false); }
TEST(FiniteStrain, AHomogeneousDeformationIsExactWithFBarIn2D) { check_homogeneous_deformation<2>(true); }
TEST(FiniteStrain, AHomogeneousDeformationIsExactWithFBarIn3D) { check_homogeneous_deformation<3>(true); }

TEST(FiniteStrain, ARigidRotationOfAPrestressedSpecimenAddsNoStress)
{
  // The left and right sides (ids 0, 1) held at u = (F - I) X, top and bottom free: t in [0, 1],
  // F = I + t (F0 - I) (stretch 10 %, compress 5 %), a non-uniform state; t in [1, 2], F = Q(90 (t - 1)
  // deg) F0, a rigid rotation of it. The mean Cauchy stress must turn with it, Q sigma0 Q^T, and the
  // reactions Q R0; Newton converges quadratically in every step. The small-strain solver, which sees
  // Q F0 - I as a strain, does not.
  const std::string c = "cos(pi/2*(t-1))", s = "sin(pi/2*(t-1))";
  auto stage = [&](const std::string &first, const std::string &second) { return "(t<=1 ? " + first + " : " + second + ")"; };
  const std::vector<std::string> F = {stage("1 + 0.1*t", "1.1*" + c), stage("0", "-0.95*" + s),
                                      stage("0", "1.1*" + s), stage("1 - 0.05*t", "0.95*" + c)};
  auto run = [&](const std::string &kinematics, double end) {
    std::string text = box_case(2, homogeneous_displacement(F, 2), kinematics, end, 0.25);
    for (const std::string side : {"set boundary id = 2", "set boundary id = 3"})
      text.replace(text.find(side), side.size(), "set boundary id = -1");
    auto p                             = parse_case(text);
    p.verification.exact_displacement.clear();
    p.linear_solver.relative_tolerance = 1e-14;
    auto material                      = p.material.create<2>(MPI_COMM_WORLD);
    return macro::run_quasistatic<2>(p, *material, MPI_COMM_WORLD);
  };
  for (const std::string kinematics : {"finite strain", "small strain"})
    {
      const auto stretched = run(kinematics, 1.0);
      ASSERT_TRUE(stretched.completed) << stretched.message;
      Eigen::Matrix2d sigma0;
      sigma0 << stretched.average_stress[0], stretched.average_stress[1], stretched.average_stress[2],
        stretched.average_stress[3];
      EXPECT_GT(std::abs(stretched.max_stress[0] - stretched.min_stress[0]), 1e-3 * sigma0.norm()) << "uniform?";
      for (const double end : {1.5, 2.0}) // 45 and 90 degrees
        {
          const auto turned = run(kinematics, end);
          ASSERT_TRUE(turned.completed) << kinematics << ": " << turned.message;
          const double    angle = M_PI / 2 * (end - 1);
          Eigen::Matrix2d Q;
          Q << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
          const Eigen::Matrix2d expected = Q * sigma0 * Q.transpose();
          double                error    = 0;
          for (int k = 0; k < 4; ++k)
            error = std::max(error, std::abs(turned.average_stress[k] - expected(k / 2, k % 2)) / sigma0.norm());
          const Eigen::Vector2d R0(stretched.reactions.at(1)[0], stretched.reactions.at(1)[1]);
          const Eigen::Vector2d R(turned.reactions.at(1)[0], turned.reactions.at(1)[1]);
          if (kinematics == "small strain")
            {
              EXPECT_GT(error, 0.05) << "the small-strain solver turned the stress?";
              continue;
            }
          EXPECT_LT(error, 1e-9) << "turned by " << angle << " rad";
          EXPECT_LT((R - Q * R0).norm(), 1e-9 * R0.norm()) << "turned by " << angle << " rad";
          for (const auto &step : turned.steps)
            {
              EXPECT_GE(step.residuals.size(), 3u) << "step " << step.step << ": a trivial Newton problem";
              EXPECT_GT(newton_order(step.residuals), 1.8) << "step " << step.step;
            }
        }
    }
}

namespace
{
  /// Time (4 steps to t = 1), Newton to 1e-12, neo-Hookean, output without fields: the end of a case.
  std::string four_steps_neo_hookean()
  {
    std::ostringstream s;
    s << "subsection Time\n set end time = 1\n set initial step = 0.25\n set maximum step = 0.25\nend\n"
      << "subsection Newton\n set residual tolerance = 1e-12\n set displacement tolerance = 1e-12\nend\n"
      << "subsection Material\n set model = neo-hookean\n set Young's modulus = " << young
      << "\n set Poisson's ratio = " << poisson << "\nend\n"
      << "subsection Output\n set folder = " << folder() << "\n set fields = false\n set print newton iterations = false\nend\n";
    return s.str();
  }

  /// A 2 x 1 block on rollers (x = 0 in x, y = 0 in y), a load on top (id 3): a pressure or a traction.
  std::string loaded_block(const std::string &load, const std::string &kinematics)
  {
    std::ostringstream s;
    s << "set dimension = 2\nsubsection Geometry\n set type = box\n set subdivisions = 2, 2\n set upper corner = 2, 1\n"
      << " set distortion = 0.2\nend\n"
      << "subsection Finite element\n set kinematics = " << kinematics << "\nend\n"
      << "subsection Boundary conditions\n"
      << " subsection Boundary 1\n  set boundary id = 0\n  set type = displacement\n  set components = x\n"
      << "  set function = 0\n end\n"
      << " subsection Boundary 2\n  set boundary id = 2\n  set type = displacement\n  set components = y\n"
      << "  set function = 0\n end\n"
      << " subsection Boundary 3\n  set boundary id = 3\n  set type = " << load << "\n end\n"
      << "end\n"
      << four_steps_neo_hookean();
    return s.str();
  }
} // namespace

TEST(FiniteStrain, APressureFollowsTheDeformedSurfaceAndATractionIsPerReferenceArea)
{
  // Uniaxial compression by 0.2 E on top: the state is homogeneous. A pressure acts on the deformed
  // edge, so the Cauchy stress is -p; a traction (0, -p) is per reference length, so the Cauchy stress
  // is -p / F_xx (F_xx > 1: the block widens). Newton converges quadratically with both; the pressure's
  // with its load stiffness.
  const double p = 0.2 * young;
  std::map<std::string, macro::RunSummary> runs;
  for (const std::string load : {"pressure\n  set function = t*2e6", "traction\n  set function = 0; -t*2e6"})
    {
      auto prm      = parse_case(loaded_block(load, "finite strain"));
      prm.linear_solver.relative_tolerance = 1e-14;
      auto material = prm.material.create<2>(MPI_COMM_WORLD);
      runs[load.substr(0, 8)] = macro::run_quasistatic<2>(prm, *material, MPI_COMM_WORLD);
      const auto &summary     = runs[load.substr(0, 8)];
      ASSERT_TRUE(summary.completed) << load << ": " << summary.message;
      for (const auto &step : summary.steps)
        EXPECT_GT(newton_order(step.residuals), 1.8) << load << ", step " << step.step;
      EXPECT_NEAR(summary.min_stress[0], 0, 1e-9 * p) << load;
      EXPECT_NEAR(summary.max_stress[0], 0, 1e-9 * p) << load;
      EXPECT_NEAR(summary.min_stress[3], summary.max_stress[3], 1e-9 * p) << load << ": not homogeneous";
    }
  EXPECT_NEAR(runs["pressure"].average_stress[3], -p, 1e-9 * p);
  // F_xx from the strain output, log V = log F for this diagonal F
  const double F_xx = std::exp(runs["traction"].average_strain[0]);
  EXPECT_GT(F_xx, 1.02);
  EXPECT_NEAR(runs["traction"].average_stress[3], -p / F_xx, 1e-9 * p);
  // The top reaction-free edge: the bottom support carries the load, -p times the deformed width
  const double width = 2 * std::exp(runs["pressure"].average_strain[0]);
  EXPECT_NEAR(runs["pressure"].reactions.at(2)[1], p * width, 1e-8 * p);
  EXPECT_NEAR(runs["traction"].reactions.at(2)[1], p * 2, 1e-8 * p);
}

TEST(FiniteStrain, AFollowerPressureIn3DGivesItsCauchyStressAndQuadraticNewton)
{
  // A 2 x 1 x 1 block compressed by p = 0.2 E on top (id 3): on rollers (x = 0, y = 0, z = 0 held
  // normally) the state is homogeneous and sigma_yy = -p exactly; on a fixed base the top face tilts and
  // distorts, and Newton stays quadratic only if the pressure's load stiffness is right.
  const double p = 0.2 * young;
  // The fixed base again with F-bar (the mean dilatation): its consistent tangent has the second
  // derivatives of F-bar, and Newton stays quadratic with them.
  for (const auto &[rollers, volumetric] : {std::pair{true, "pointwise"}, {false, "pointwise"}, {false, "cell mean"}})
    {
      std::ostringstream s;
      s << "set dimension = 3\nsubsection Geometry\n set type = box\n set subdivisions = 2, 2, 2\n"
        << " set upper corner = 2, 1, 1\n set distortion = 0.2\nend\n"
        << "subsection Finite element\n set kinematics = finite strain\n set volumetric strain = " << volumetric
        << "\nend\n"
        << "subsection Boundary conditions\n";
      if (rollers)
        for (const auto &[slot, id, component] : {std::tuple{1, 0, "x"}, {2, 2, "y"}, {3, 4, "z"}})
          s << " subsection Boundary " << slot << "\n  set boundary id = " << id << "\n  set type = displacement\n"
            << "  set components = " << component << "\n  set function = 0\n end\n";
      else
        s << " subsection Boundary 1\n  set boundary id = 2\n  set type = displacement\n  set function = 0\n end\n";
      s << " subsection Boundary 4\n  set boundary id = 3\n  set type = pressure\n  set function = t*" << p << "\n end\n"
        << "end\n"
        << four_steps_neo_hookean();
      auto prm = parse_case(s.str());
      prm.linear_solver.relative_tolerance = 1e-14;
      auto       material = prm.material.create<3>(MPI_COMM_WORLD);
      const auto summary  = macro::run_quasistatic<3>(prm, *material, MPI_COMM_WORLD);
      ASSERT_TRUE(summary.completed) << (rollers ? "rollers: " : "fixed base: ") << volumetric << ": " << summary.message;
      for (const auto &step : summary.steps)
        {
          EXPECT_GE(step.residuals.size(), 3u) << "step " << step.step;
          EXPECT_GT(newton_order(step.residuals), 1.8)
            << (rollers ? "rollers" : "fixed base") << ", " << volumetric << ", step " << step.step;
        }
      if (rollers)
        {
          EXPECT_NEAR(summary.min_stress[4], -p, 1e-9 * p);
          EXPECT_NEAR(summary.max_stress[4], -p, 1e-9 * p);
          EXPECT_NEAR(summary.max_stress[0], 0, 1e-9 * p);
        }
    }
}

TEST(FiniteStrain, TheSmallStrainSolutionIsRecoveredAsTheLoadGoesToZero)
{
  // The pressure-loaded block of the test above, not homogeneous now (a fixed bottom), at p = s E:
  // the finite-strain neo-Hookean and the small-strain linear elastic reactions differ by O(s^2), so
  // their relative difference falls like s.
  std::vector<double> difference;
  for (const double scale : {1e-2, 1e-3, 1e-4})
    {
      std::map<std::string, double> bottom_reaction;
      for (const std::string kinematics : {"finite strain", "small strain"})
        {
          std::ostringstream load;
          load << "pressure\n  set function = t*" << scale * young;
          std::string text = loaded_block(load.str(), kinematics);
          const auto  at   = text.find("set components = y");
          text.replace(at, std::string("set components = y").size(), "set components = all");
          auto prm = parse_case(text);
          prm.linear_solver.relative_tolerance = 1e-14;
          auto material = prm.material.create<2>(MPI_COMM_WORLD);
          const auto summary = macro::run_quasistatic<2>(prm, *material, MPI_COMM_WORLD);
          ASSERT_TRUE(summary.completed) << kinematics << ": " << summary.message;
          bottom_reaction[kinematics] = summary.reactions.at(2)[1];
        }
      difference.push_back(std::abs(bottom_reaction["finite strain"] - bottom_reaction["small strain"]) /
                           std::abs(bottom_reaction["small strain"]));
      EXPECT_GT(std::abs(bottom_reaction["small strain"]), 0);
    }
  for (std::size_t k = 0; k + 1 < difference.size(); ++k)
    {
      const double ratio = difference[k] / difference[k + 1];
      EXPECT_GT(ratio, 7) << "load scale " << k;
      EXPECT_LT(ratio, 13) << "load scale " << k;
    }
  EXPECT_LT(difference.back(), 1e-3);
}

TEST(FiniteStrain, FBarKeepsQ1FromLockingNearIncompressibility)
{
  // Kirsch's plate (prm/macro/kirsch_2d.prm) at nu = 0.4999 and a load of S = 3e4 Pa (strains 3e-5, so
  // the small-strain solution is the exact one to about that) with finite strain: pointwise Q1 locks
  // (the small-strain solver's L2 error is 5.1 % at refinement 3), F-bar does not (0.076 % there).
  // With lambda = 1.7e12 Pa the round-off of P (mu F + (lambda ln J - mu) F^-T) is near 1e-4 Pa, so
  // Newton is asked for 1e-7 of |f_int|, not 1e-10.
  const double       nu = 0.4999, E = 1e9, mu = E / (2 * (1 + nu));
  std::ostringstream constants;
  constants << std::setprecision(15) << "S=3e4, a=0.5, mu=" << mu << ", kappa=" << 3 - 4 * nu;
  std::map<std::string, double> error;
  for (const std::string volumetric : {"pointwise", "cell mean"})
    {
      std::ifstream     file(std::string(FE2DEM_PRM_DIR) + "/macro/kirsch_2d.prm");
      std::stringstream text;
      text << file.rdbuf();
      std::string prm = text.str();
      for (const auto &[from, to] : std::vector<std::pair<std::string, std::string>>{
             {"S=1e6, a=0.5, mu=384615384.615385, kappa=1.8", constants.str()},
             {"set Poisson's ratio = 0.3", "set Poisson's ratio = 0.4999"},
             {"set model           = linear elastic", "set model = neo-hookean"},
             {"set global refinements = 2", "set global refinements = 3"},
             {"set degree = 1", "set degree = 1\n  set kinematics = finite strain\n  set volumetric strain = " + volumetric},
             {"output/macro/kirsch_2d", folder() + volumetric.substr(0, 1)}})
        {
          const auto at = prm.find(from);
          ASSERT_NE(at, std::string::npos) << from;
          prm.replace(at, from.size(), to);
        }
      auto p                         = parse_case(prm);
      p.output.write_fields          = false;
      p.newton.residual_tolerance    = 1e-7;
      p.newton.displacement_tolerance = 1e-7;
      auto       material   = p.material.create<2>(MPI_COMM_WORLD);
      const auto summary    = macro::run_quasistatic<2>(p, *material, MPI_COMM_WORLD);
      ASSERT_TRUE(summary.completed) << volumetric << ": " << summary.message;
      error[volumetric] = summary.error_l2 / summary.exact_l2_norm;
    }
  EXPECT_GT(error["pointwise"], 3e-2);
  EXPECT_LT(error["cell mean"], 1e-3);
  std::printf("Kirsch at nu = 0.4999, finite strain: L2 error pointwise %.3g, F-bar %.3g\n", error["pointwise"],
              error["cell mean"]);
}

TEST(FiniteStrain, AMaterialWithoutAFiniteStrainFormIsRefusedByName)
{
  const std::string u = "t*0.01*x; 0";
  auto              p = parse_case(box_case(2, u, "finite strain", 1, 1, "von mises"));
  auto              material = p.material.create<2>(MPI_COMM_WORLD);
  const std::string why = fe2dem::testing::input_error_of_run<2>(p, *material);
  ASSERT_FALSE(why.empty()) << "von mises with finite strain was accepted";
  EXPECT_NE(why.find("'von mises' has no finite-strain form"), std::string::npos) << why;
}
