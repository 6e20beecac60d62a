// The macro solver on real deal.II components, at 1 rank and (ctest macro.mpi2) at 2 ranks:
// patch tests, convergence to Kirsch's solution, quadratic Newton convergence with the algorithmic
// tangent of von Mises plasticity, cutback and a clean stop, bad set-ups named.
#include <fe2dem/coupling/analytic_materials.h>
#include <fe2dem/macro/parameters.h>
#include <fe2dem/macro/quasistatic_solver.h>
#include <fe2dem/micro/types.h>

#include "macro_test_helpers.h"

#include <deal.II/base/mpi.h>
#include <deal.II/base/parameter_handler.h>

#include <gtest/gtest.h>

#include <iostream>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

using namespace fe2dem;

namespace
{
  macro::Parameters parse(const std::string &text) { return fe2dem::testing::parse_prm(text); }

  std::string read_file(const std::string &path)
  {
    std::ifstream     f(path);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  }

  std::string output_folder(const std::string &name)
  {
    const auto *info = ::testing::UnitTest::GetInstance()->current_test_info();
    return "macro-test-output/" + std::string(info->test_suite_name()) + "." + info->name() + name;
  }

  /// Dirichlet data u = t (A x + b) on every side of a box; the exact solution is that field.
  std::string patch_prm(int dim, int degree, const std::string &folder)
  {
    const std::string u = dim == 2 ? "t*(1e-3*x + 2e-4*y + 1e-4); t*(-3e-4*x + 5e-4*y - 2e-4)"
                                   : "t*(1e-3*x + 2e-4*y - 1e-4*z + 1e-4); t*(-3e-4*x + 5e-4*y + 2e-4*z); "
                                     "t*(1e-4*x - 2e-4*y + 4e-4*z - 3e-4)";
    std::ostringstream s;
    s << "set dimension = " << dim << "\n"
      << "subsection Geometry\n set type = box\n set subdivisions = " << (dim == 2 ? "3, 2" : "2, 2, 2")
      << "\n set upper corner = 2, 1, 1\n set global refinements = 1\n set distortion = 0.25\nend\n"
      << "subsection Finite element\n set degree = " << degree << "\nend\n"
      << "subsection Boundary conditions\n";
    for (int b = 0; b < 2 * dim; ++b)
      s << " subsection Boundary " << b + 1 << "\n  set boundary id = " << b << "\n  set type = displacement\n"
        << "  set function = " << u << "\n end\n";
    s << "end\n"
      << "subsection Time\n set end time = 1\n set initial step = 1\nend\n"
      << "subsection Material\n set model = linear elastic\n set Young's modulus = 1e9\n set Poisson's ratio = 0.25\nend\n"
      << "subsection Verification\n set exact displacement = " << u << "\nend\n"
      << "subsection Output\n set folder = " << folder << "\n set fields = false\n set print newton iterations = false\nend\n";
    return s.str();
  }

  template <int dim>
  void check_patch(int degree, const std::string &linear_solver = "direct", bool mean_dilatation = false,
                   double second_gradient = 0)
  {
    auto p = parse(patch_prm(dim, degree, output_folder("")));
    p.discretization.mean_dilatation   = mean_dilatation;
    p.discretization.second_gradient_modulus = second_gradient;
    p.discretization.second_gradient_penalty = second_gradient > 0 ? 4e8 : 0.0;
    p.linear_solver.type               = linear_solver;
    p.linear_solver.relative_tolerance = 1e-14;
    auto       material = p.material.create<dim>(MPI_COMM_WORLD);
    const auto summary  = macro::run_quasistatic<dim>(p, *material, MPI_COMM_WORLD);
    ASSERT_TRUE(summary.completed) << summary.message;
    // Exact to round-off: the linear field is in the FE space for any (distorted) mesh of Q1/Q2.
    EXPECT_LT(summary.error_l2 / summary.exact_l2_norm, linear_solver == "direct" ? 1e-11 : 1e-10);
    // The stress is uniform, C : sym(A), at every material point.
    coupling::Tensor2<dim> strain{};
    const double a2[4] = {1e-3, 0.5 * (2e-4 - 3e-4), 0.5 * (2e-4 - 3e-4), 5e-4};
    const double a3[9] = {1e-3, 0.5 * (2e-4 - 3e-4), 0.5 * (-1e-4 + 1e-4), 0.5 * (2e-4 - 3e-4), 5e-4,
                          0.5 * (2e-4 - 2e-4), 0.5 * (-1e-4 + 1e-4), 0.5 * (2e-4 - 2e-4), 4e-4};
    for (int k = 0; k < dim * dim; ++k)
      strain[k] = dim == 2 ? a2[k] : a3[k];
    coupling::LinearElasticMaterial<dim>       elastic(coupling::isotropic_voigt_stiffness<dim>(1e9, 0.25));
    std::vector<coupling::MaterialResponse<dim>> r;
    elastic.evaluate({{coupling::MaterialPointId{}, strain}}, false, r);
    for (int k = 0; k < dim * dim; ++k)
      {
        EXPECT_NEAR(summary.min_stress[k], r[0].stress[k], 1e-9 * 1e6) << "component " << k;
        EXPECT_NEAR(summary.max_stress[k], r[0].stress[k], 1e-9 * 1e6) << "component " << k;
      }
  }

  std::string replace(std::string s, const std::string &from, const std::string &to)
  {
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos)
      s.replace(at, from.size(), to);
    return s;
  }

  std::string example(const std::string &name) { return read_file(std::string(FE2DEM_PRM_DIR) + "/macro/" + name); }

  /// Linear elastic, but a point whose trial strain is more than `limit` (Frobenius) from its committed
  /// strain answers 'not converged' - like a DEM RVE whose relaxation hit its cap on a large increment.
  class UnrelaxedAboveAnIncrement : public coupling::MaterialEvaluator<2>
  {
  public:
    explicit UnrelaxedAboveAnIncrement(double limit)
      : limit_(limit)
      , elastic_(coupling::isotropic_voigt_stiffness<2>(1e9, 0.25))
    {}
    std::string name() const override { return "unrelaxed above an increment"; }
    void        setup(const std::vector<coupling::MaterialPointId> &points) override { elastic_.setup(points); }
    void        evaluate(const std::vector<coupling::MaterialRequest<2>> &requests, bool need_tangent,
                         std::vector<coupling::MaterialResponse<2>> &responses) override
    {
      elastic_.evaluate(requests, need_tangent, responses);
      for (std::size_t k = 0; k < requests.size(); ++k)
        {
          const auto key = std::make_pair(requests[k].id.cell, requests[k].id.q);
          trial_[key]    = requests[k].strain;
          const auto committed = committed_.count(key) ? committed_[key] : coupling::Tensor2<2>{};
          double     d2        = 0;
          for (int i = 0; i < 4; ++i)
            d2 += (requests[k].strain[i] - committed[i]) * (requests[k].strain[i] - committed[i]);
          if (std::sqrt(d2) > limit_)
            responses[k].status = coupling::MaterialStatus::not_converged;
        }
    }
    void commit() override
    {
      for (const auto &[key, strain] : trial_)
        committed_[key] = strain;
      elastic_.commit();
    }
    void   rollback() override { trial_.clear(), elastic_.rollback(); }

  private:
    double                                                                 limit_;
    coupling::LinearElasticMaterial<2>                                     elastic_;
    std::map<std::pair<std::uint64_t, unsigned>, coupling::Tensor2<2>>     committed_, trial_;
  };

  /// Linear elastic plus a deterministic noise of the strain that changes with any change of the strain
  /// (a hash of it), with the elastic tangent: Newton stalls at a residual set by the noise, as on the
  /// stress response of relaxed DEM RVEs (chaotic in the trial strain).
  class RoughElastic : public coupling::MaterialEvaluator<2>
  {
  public:
    RoughElastic(double amplitude, double wavelength)
      : amplitude_(amplitude)
      , period_(wavelength)
      , elastic_(coupling::isotropic_voigt_stiffness<2>(1e9, 0.25))
    {}
    std::string name() const override { return "rough elastic"; }
    void        setup(const std::vector<coupling::MaterialPointId> &points) override { elastic_.setup(points); }
    void        evaluate(const std::vector<coupling::MaterialRequest<2>> &requests, bool need_tangent,
                         std::vector<coupling::MaterialResponse<2>> &responses) override
    {
      std::vector<coupling::MaterialRequest<2>> rough = requests;
      for (auto &r : rough)
        for (int i = 0; i < 4; ++i)
          {
            double hash = std::sin(r.strain[i] / period_ + 0.7 * i) * 43758.5453;
            r.strain[i] += amplitude_ * (hash - std::floor(hash) - 0.5);
          }
      elastic_.evaluate(rough, need_tangent, responses);
    }
    void commit() override { elastic_.commit(); }
    void rollback() override { elastic_.rollback(); }

  private:
    double                             amplitude_, period_;
    coupling::LinearElasticMaterial<2> elastic_;
  };
} // namespace

TEST(PatchTest, Q1In2D) { check_patch<2>(1); }
TEST(PatchTest, Q2In2D) { check_patch<2>(2); }
TEST(PatchTest, Q1In3D) { check_patch<3>(1); }
TEST(PatchTest, Q2In3D) { check_patch<3>(2); }
TEST(PatchTest, Q1In3DWithCgAndAlgebraicMultigrid) { check_patch<3>(1, "cg amg"); }
TEST(PatchTest, Q2In2DWithCgAndAlgebraicMultigrid) { check_patch<2>(2, "cg amg"); }
// B-bar passes the patch test: a linear field has the same volumetric strain at every point of a cell.
// A homogeneous strain: psi = Grad u is uniform, the double stress and lambda vanish, u is exact.
TEST(PatchTest, Q2Q1Q1SecondGradientIn2D) { check_patch<2>(2, "direct", false, 1e3); }
TEST(PatchTest, Q2Q1Q1SecondGradientIn3D) { check_patch<3>(2, "direct", false, 1e3); }
TEST(PatchTest, Q2Q1Q1SecondGradientWithTheCellMeanDilatation) { check_patch<2>(2, "direct", true, 1e3); }

TEST(PatchTest, Q1In2DWithTheCellMeanDilatation) { check_patch<2>(1, "direct", true); }
TEST(PatchTest, Q1In3DWithTheCellMeanDilatation) { check_patch<3>(1, "direct", true); }

namespace
{
  /// A Kirsch prm text at a global refinement, with `finite_element` in place of "set degree = 1", run
  /// without output into this test's folder + `tag`.
  macro::RunSummary run_kirsch(std::string text, int refinement, const std::string &finite_element, const std::string &tag)
  {
    text = replace(text, "set global refinements = 2", "set global refinements = " + std::to_string(refinement));
    text = replace(text, "set degree = 1", finite_element);
    text = replace(text, "output/macro/kirsch_2d", output_folder(tag));
    auto p                = parse(text);
    p.output.write_fields = false;
    p.output.print_newton = false;
    auto material         = p.material.create<2>(MPI_COMM_WORLD);
    return macro::run_quasistatic<2>(p, *material, MPI_COMM_WORLD);
  }
} // namespace

TEST(Kirsch, ConvergesAtTheExpectedOrders)
{
  // prm/macro/kirsch_2d.prm: the exact Kirsch displacement on the outer edges. Expected orders
  // (Ciarlet 1978, Thm 3.2.2 with the Aubin-Nitsche argument): L2 h^(p+1), H1 seminorm h^p.
  for (int degree : {1, 2})
    {
      std::vector<double> l2, h1, peak;
      for (int refinement = 1; refinement <= 3; ++refinement)
        {
          const auto summary = run_kirsch(example("kirsch_2d.prm"), refinement, "set degree = " + std::to_string(degree),
                                          std::to_string(degree) + std::to_string(refinement));
          ASSERT_TRUE(summary.completed) << summary.message;
          l2.push_back(summary.error_l2);
          h1.push_back(summary.error_h1);
          peak.push_back(summary.max_stress[0] / 1e6);
        }
      const double rate_l2 = std::log2(l2[1] / l2[2]), rate_h1 = std::log2(h1[1] / h1[2]);
      // Measured: Q1 1.89 / 0.99, Q2 2.79 / 1.85 (pre-asymptotic near the hole at these sizes).
      EXPECT_GT(rate_l2, degree == 1 ? 1.8 : 2.6) << "degree " << degree;
      EXPECT_GT(rate_h1, degree == 1 ? 0.95 : 1.75) << "degree " << degree;
      // Stress concentration sigma_xx(0, a) = 3 S (Kirsch 1898): the largest sigma_xx over the
      // Gauss points approaches 3 S from below as they approach the hole.
      EXPECT_LT(std::abs(peak[2] - 3), std::abs(peak[0] - 3));
      EXPECT_NEAR(peak[2], 3.0, degree == 1 ? 0.25 : 0.1);
    }
}

TEST(Kirsch, TheCellMeanDilatationKeepsQ1FromLockingNearIncompressibility)
{
  // Kirsch at nu = 0.4999 (plane strain: kappa = 3 - 4 nu). Pointwise Q1 locks: its L2 error stays at
  // 4-6 % over refinements 1-4 (measured 6.1, 5.6, 5.1, 4.2 %); with the cell's mean volumetric
  // strain it converges at order 2 as for a compressible material (1.07, 0.29, 0.076, 0.019 %).
  const double nu = 0.4999, young = 1e9, mu = young / (2 * (1 + nu));
  std::map<std::string, std::vector<double>> l2, h1;
  for (const std::string volumetric : {"pointwise", "cell mean"})
    for (int refinement = 2; refinement <= 3; ++refinement)
      {
        std::ostringstream constants;
        constants << std::setprecision(15) << "S=1e6, a=0.5, mu=" << mu << ", kappa=" << 3 - 4 * nu;
        std::string text = example("kirsch_2d.prm");
        text = replace(text, "S=1e6, a=0.5, mu=384615384.615385, kappa=1.8", constants.str());
        text = replace(text, "set Poisson's ratio = 0.3", "set Poisson's ratio = 0.4999");
        const auto summary = run_kirsch(text, refinement, "set degree = 1\n  set volumetric strain = " + volumetric,
                                        volumetric.substr(0, 1) + std::to_string(refinement));
        ASSERT_TRUE(summary.completed) << summary.message;
        l2[volumetric].push_back(summary.error_l2 / summary.exact_l2_norm);
        h1[volumetric].push_back(summary.error_h1);
      }
  EXPECT_GT(std::log2(l2["cell mean"][0] / l2["cell mean"][1]), 1.8);
  EXPECT_GT(std::log2(h1["cell mean"][0] / h1["cell mean"][1]), 0.9);
  EXPECT_LT(l2["cell mean"][1], 1e-3);
  EXPECT_GT(l2["pointwise"][1], 3e-2); // locked: the test fails if the option does nothing
  EXPECT_LT(std::log2(l2["pointwise"][0] / l2["pointwise"][1]), 0.5);
}

namespace
{
  /// prm/macro/plate_hole_plastic_2d.prm writing into this test's own folder.
  macro::Parameters plastic_plate()
  {
    const std::string text = example("plate_hole_plastic_2d.prm");
    return parse(replace(text, "output/macro/plate_hole_plastic_2d", output_folder("")));
  }

  /// The plastic plate without output, at most `iterations` Newton iterations a step and no cutback.
  macro::Parameters quiet_plastic_plate(unsigned int iterations)
  {
    auto p                      = plastic_plate();
    p.output.write_fields       = false;
    p.output.print_newton       = false;
    p.newton.maximum_iterations = iterations;
    p.time.maximum_cutbacks     = 0;
    return p;
  }

  void check_quadratic_convergence(bool mean_dilatation)
  {
    auto p = plastic_plate();
    p.output.write_fields = false;
    p.discretization.mean_dilatation = mean_dilatation;
    auto       material   = p.material.create<2>(MPI_COMM_WORLD);
    const auto summary    = macro::run_quasistatic<2>(p, *material, MPI_COMM_WORLD);
    ASSERT_TRUE(summary.completed) << summary.message;
    ASSERT_EQ(summary.steps.size(), 5u);
    for (const auto &s : summary.steps)
      {
        // Order estimates p = log(r_k+1 / r_k) / log(r_k / r_k-1) over the triples above round-off; the
        // best one is ~2 for Newton with the consistent tangent, ~1 for a modified or secant tangent.
        const auto  &r     = s.residuals;
        double       order = 0;
        for (std::size_t k = 1; k + 1 < r.size(); ++k)
          if (r[k + 1] > 1e-11 * r[0] && r[k + 1] < r[k] && r[k] < r[k - 1])
            order = std::max(order, std::log(r[k + 1] / r[k]) / std::log(r[k] / r[k - 1]));
        EXPECT_GT(order, 1.8) << "step " << s.step;
        EXPECT_LE(s.iterations, 8u) << "step " << s.step;
      }
  }
} // namespace

TEST(Newton, QuadraticConvergenceWithTheAlgorithmicTangent) { check_quadratic_convergence(false); }
// B-bar's tangent, the sum of Bbar_i : C : Bbar_j, is consistent with its residual as well.
TEST(Newton, QuadraticConvergenceWithTheAlgorithmicTangentAndTheCellMeanDilatation) { check_quadratic_convergence(true); }

TEST(Newton, AStrainCorrectionLimitFixedOrGrowingKeepsTheSolution)
{
  auto p = quiet_plastic_plate(100);
  auto run_with = [&](double limit, double growth, const std::string &name) {
    p.newton.maximum_strain_correction = limit;
    p.newton.strain_correction_growth  = growth;
    p.output.folder                    = output_folder(name);
    auto material                      = p.material.create<2>(MPI_COMM_WORLD);
    return macro::run_quasistatic<2>(p, *material, MPI_COMM_WORLD);
  };
  const auto free_run = run_with(0, 1, "free");
  const auto fixed    = run_with(3e-4, 1, "fixed");
  const auto growing  = run_with(3e-4, 2, "growing");
  ASSERT_TRUE(free_run.completed && fixed.completed && growing.completed) << growing.message;
  ASSERT_EQ(growing.steps.size(), free_run.steps.size());
  auto iterations = [](const auto &run) {
    unsigned int n = 0;
    for (const auto &s : run.steps)
      n += s.iterations;
    return n;
  };
  // A limit far below the plastic corrections of this plate: every correction is scaled to it, so more
  // iterations reach the same equilibrium (the same steps, within the Newton tolerance). The plate's
  // linearization is exact up to the return mapping: the ratio test passes, a growing limit doubles up
  // to 4 x 3e-4 within a step, and fewer corrections are cut than with the fixed limit.
  std::cout << "Newton iterations: no limit " << iterations(free_run) << ", fixed limit " << iterations(fixed)
            << ", growing limit " << iterations(growing) << std::endl;
  ASSERT_EQ(fixed.steps.size(), free_run.steps.size());
  EXPECT_GT(iterations(fixed), iterations(free_run) + 5);
  EXPECT_LT(iterations(growing), iterations(fixed) - 5);
  EXPECT_GE(iterations(growing), iterations(free_run));
  for (unsigned int ij = 0; ij < 4; ++ij)
    {
      EXPECT_NEAR(fixed.average_stress[ij], free_run.average_stress[ij], 1e-5 * std::abs(free_run.average_stress[3]));
      EXPECT_NEAR(growing.average_stress[ij], free_run.average_stress[ij], 1e-5 * std::abs(free_run.average_stress[3]));
    }
}

namespace
{
  /// Modified Newton over any material: the tangents of a step's first request are returned for the
  /// rest of the step, until refresh_tangents() asks for the current ones (as the DEM pool does).
  class StepTangent : public coupling::MaterialEvaluator<2>
  {
  public:
    explicit StepTangent(std::unique_ptr<coupling::MaterialEvaluator<2>> material)
      : material_(std::move(material))
    {}
    std::string name() const override { return "step tangent of " + material_->name(); }
    void        setup(const std::vector<coupling::MaterialPointId> &points) override { material_->setup(points); }
    void        evaluate(const std::vector<coupling::MaterialRequest<2>> &requests, bool need_tangent,
                         std::vector<coupling::MaterialResponse<2>> &responses) override
    {
      material_->evaluate(requests, need_tangent, responses);
      if (!need_tangent)
        return;
      for (std::size_t k = 0; k < requests.size(); ++k)
        {
          const auto key = std::make_pair(requests[k].id.cell, requests[k].id.q);
          auto       it  = tangents_.find(key);
          if (it == tangents_.end() || refresh_)
            tangents_[key] = responses[k].tangent;
          else
            responses[k].tangent = it->second;
        }
      refresh_ = false;
    }
    void refresh_tangents() override { refresh_ = true, ++refreshes; }
    void commit() override { material_->commit(), tangents_.clear(); }
    void rollback() override { material_->rollback(), tangents_.clear(); }

    unsigned int refreshes = 0;

  private:
    std::unique_ptr<coupling::MaterialEvaluator<2>>                       material_;
    std::map<std::pair<std::uint64_t, unsigned>, coupling::Tensor4<2>>    tangents_;
    bool                                                                  refresh_ = false;
  };
} // namespace

TEST(Newton, RefreshingTheTangentAfterAPoorCorrectionRescuesModifiedNewton)
{
  auto p = quiet_plastic_plate(200);
  auto run_with = [&](bool step_tangent, bool refresh, const std::string &name, unsigned int &refreshes) {
    p.newton.refresh_tangent_on_poor_correction = refresh;
    p.output.folder                             = output_folder(name);
    if (!step_tangent)
      {
        auto material = p.material.create<2>(MPI_COMM_WORLD);
        return macro::run_quasistatic<2>(p, *material, MPI_COMM_WORLD);
      }
    StepTangent material(p.material.create<2>(MPI_COMM_WORLD));
    const auto  summary = macro::run_quasistatic<2>(p, material, MPI_COMM_WORLD);
    refreshes           = material.refreshes;
    return summary;
  };
  unsigned int none = 0, refreshes_off = 0, refreshes_on = 0;
  const auto   newton    = run_with(false, false, "newton", none);
  const auto   modified  = run_with(true, false, "modified", refreshes_off);
  const auto   refreshed = run_with(true, true, "refreshed", refreshes_on);
  // The plate yields within each step: with the tangent of the step's start (elastic where the plate
  // starts to yield) modified Newton converges linearly, too slowly for step 2 in 200 iterations
  // (measured: 36 iterations for step 1, then none). Refreshed after each correction that the ratio
  // test calls poor it completes: 112 iterations, 13 refreshes over the 5 steps.
  ASSERT_TRUE(newton.completed) << newton.message;
  EXPECT_FALSE(modified.completed);
  EXPECT_EQ(refreshes_off, 0u);
  ASSERT_TRUE(refreshed.completed) << refreshed.message;
  ASSERT_EQ(refreshed.steps.size(), newton.steps.size());
  unsigned int n_refreshed = 0, recorded = 0;
  for (const auto &s : refreshed.steps)
    n_refreshed += s.iterations, recorded += s.tangent_refreshes;
  std::cout << "Newton iterations with refreshed tangents " << n_refreshed << " (" << refreshes_on << " refreshes)"
            << std::endl;
  EXPECT_GT(refreshes_on, 0u);
  EXPECT_EQ(recorded, refreshes_on);
  for (unsigned int ij = 0; ij < 4; ++ij)
    EXPECT_NEAR(refreshed.average_stress[ij], newton.average_stress[ij], 1e-5 * std::abs(newton.average_stress[3]));
}

namespace
{
  /// The 2D Q1 patch with fixed steps dt, no output, at most `iterations` Newton iterations a step.
  macro::Parameters quiet_patch(double dt, unsigned int iterations)
  {
    auto p                      = parse(patch_prm(2, 1, output_folder("")));
    p.output.write_fields       = false;
    p.output.print_newton       = false;
    p.time.initial_step         = dt;
    p.time.maximum_step         = dt;
    p.newton.maximum_iterations = iterations;
    return p;
  }
} // namespace

namespace
{
  /// Two steps of the patch, no cutback, a residual tolerance the RoughElastic noise keeps out of reach.
  macro::Parameters rough_patch()
  {
    auto p                          = quiet_patch(0.5, 30);
    p.time.maximum_cutbacks         = 0;
    p.newton.residual_tolerance     = 1e-9;
    p.newton.displacement_tolerance = 1;
    p.newton.line_search_steps      = 3;
    return p;
  }
} // namespace

namespace
{
  /// A run of the solver with its standard output, the Newton log when print_newton is set.
  struct LoggedRun
  {
    macro::RunSummary summary;
    std::string       log;
  };

  LoggedRun run_logged(const macro::Parameters &p, coupling::MaterialEvaluator<2> &material)
  {
    ::testing::internal::CaptureStdout();
    auto summary = macro::run_quasistatic<2>(p, material, MPI_COMM_WORLD);
    return {std::move(summary), ::testing::internal::GetCapturedStdout()};
  }
} // namespace

TEST(Newton, TheLogNamesThePointThatLimitsACorrection)
{
  // A fixed limit of 3e-4 on the plastic plate: corrections scaled to it name the material point whose
  // strain change set the scale, and that change times the scale is the limit.
  auto p                             = quiet_plastic_plate(100);
  p.newton.maximum_strain_correction = 3e-4;
  p.output.print_newton              = true;
  auto material                      = p.material.create<2>(MPI_COMM_WORLD);
  const auto [run, log]              = run_logged(p, *material);
  ASSERT_TRUE(run.completed) << run.message;
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) != 0)
    return; // rank 0 prints
  std::istringstream lines(log);
  std::string        line;
  unsigned int       limited = 0;
  while (std::getline(lines, line))
    {
      const auto at = line.find(", trust region ");
      if (at == std::string::npos)
        continue;
      ++limited;
      const double fraction = std::stod(line.substr(at + 15));
      const auto   cell     = line.find("(cell ", at);
      const auto   change   = line.find(": |d strain| ", at);
      ASSERT_NE(cell, std::string::npos) << line;
      ASSERT_NE(change, std::string::npos) << line;
      EXPECT_NE(line.find(", q ", cell), std::string::npos) << line;
      EXPECT_LT(fraction, 1.0) << line;
      EXPECT_NEAR(fraction * std::stod(line.substr(change + 13)), 3e-4, 3e-4 * 1e-2) << line;
    }
  EXPECT_GT(limited, 5u) << log;
}

TEST(Newton, AStagnatedResidualIsAcceptedOnlyBelowTheStagnationTolerance)
{
  auto p = rough_patch();
  // noise of 1e-6 (strain) on a patch strain of about 1e-3: a relative residual floor of about 1e-3
  RoughElastic rough(1e-6, 1e-12);
  const auto   stuck = macro::run_quasistatic<2>(p, rough, MPI_COMM_WORLD);
  EXPECT_FALSE(stuck.completed) << "the noise should keep the residual above 1e-9";
  p.newton.stagnation_tolerance = 1e-2;
  p.output.folder               = output_folder("accepted");
  RoughElastic rough_accepted(1e-6, 1e-12);
  p.output.print_newton = true;
  const auto [accepted, log] = run_logged(p, rough_accepted);
  ASSERT_TRUE(accepted.completed) << accepted.message;
  EXPECT_EQ(accepted.steps.size(), 2u);
  for (const auto &step : accepted.steps)
    {
      EXPECT_TRUE(step.stagnated);
      EXPECT_LT(step.iterations, 30u);
    }
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    {
      EXPECT_NE(log.find("stagnated at the material's noise floor"), std::string::npos) << log;
    }
  std::cout << "rough patch: |R| and iterations at acceptance";
  for (const auto &step : accepted.steps)
    std::cout << ' ' << step.residuals.back() << " (" << step.iterations << ")";
  std::cout << std::endl;
  // the same floor against a stagnation tolerance below it: not accepted
  p.output.print_newton         = false;
  p.newton.stagnation_tolerance = 1e-6;
  p.output.folder               = output_folder("below");
  RoughElastic rough_below(1e-6, 1e-12);
  const auto   below = macro::run_quasistatic<2>(p, rough_below, MPI_COMM_WORLD);
  EXPECT_FALSE(below.completed);
}
TEST(Newton, AStagnatedStepGoesBackToItsBestIterateWithinTheStagnationTolerance)
{
  // The rough patch with a noise of 1e-6: the predictors leave relative residuals of 1.6e-4 and 1.3e-4
  // (2 ranks: 1.8e-4, 7.7e-5), the first corrections stagnate at 6.0e-4 and 2.6e-4 (5.3e-4, 2.5e-4),
  // and step 1 never gets below 4e-4 again in 30 iterations. With a stagnation tolerance of 2e-4 each
  // step goes back to its predictor's iterate at the first stagnated correction; without that step 1
  // would end at the iteration limit.
  auto p                        = rough_patch();
  p.newton.stagnation_tolerance = 2e-4;
  p.output.print_newton           = true;
  RoughElastic rough(1e-6, 1e-12);
  const auto [summary, log] = run_logged(p, rough);
  ASSERT_TRUE(summary.completed) << summary.message << log;
  ASSERT_EQ(summary.steps.size(), 2u);
  for (const auto &step : summary.steps)
    {
      EXPECT_TRUE(step.stagnated);
      EXPECT_LT(step.iterations, 10u);
      const auto &r = step.residuals;
      ASSERT_GE(r.size(), 3u) << log;
      // the accepted residual is the best earlier one, evaluated again to the last bit
      EXPECT_EQ(r.back(), *std::min_element(r.begin(), r.end() - 1)) << "step " << step.step;
      EXPECT_GT(r[r.size() - 2], r.back());
    }
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    {
      EXPECT_NE(log.find("back to iterate 1, accepted within Newton/stagnation tolerance"), std::string::npos) << log;
    }
}


namespace
{
  /// Linear elastic with the true tangent in even cells and twice it in odd ones: the predictor misses
  /// the linear field of the patch, every correction removes at least half of the error, and |R|
  /// decreases at every iteration without ever stagnating.
  class TooStiffTangent : public coupling::MaterialEvaluator<2>
  {
  public:
    TooStiffTangent()
      : elastic_(coupling::isotropic_voigt_stiffness<2>(1e9, 0.25))
    {}
    std::string name() const override { return "too stiff a tangent"; }
    void        setup(const std::vector<coupling::MaterialPointId> &points) override { elastic_.setup(points); }
    void        evaluate(const std::vector<coupling::MaterialRequest<2>> &requests, bool need_tangent,
                         std::vector<coupling::MaterialResponse<2>> &responses) override
    {
      elastic_.evaluate(requests, need_tangent, responses);
      if (need_tangent)
        for (std::size_t k = 0; k < responses.size(); ++k)
          if (requests[k].id.cell % 2 == 1)
            for (auto &c : responses[k].tangent)
              c *= 2;
    }
    void commit() override { elastic_.commit(); }
    void rollback() override { elastic_.rollback(); }

  private:
    coupling::LinearElasticMaterial<2> elastic_;
  };
} // namespace

TEST(Newton, ASlowDecreaseAtTheIterationLimitIsAcceptedOnlyBelowTheStagnationTolerance)
{
  // The predictor and four corrections: |R| falls at every one, and not to 1e-9.
  auto p                          = rough_patch();
  p.newton.maximum_iterations     = 5;
  p.newton.stagnation_tolerance   = 0.05;
  p.output.print_newton           = true;
  TooStiffTangent slow;
  const auto [accepted, log] = run_logged(p, slow);
  ASSERT_TRUE(accepted.completed) << accepted.message << log;
  ASSERT_EQ(accepted.steps.size(), 2u);
  for (const auto &step : accepted.steps)
    {
      EXPECT_TRUE(step.stagnated);
      const auto &r = step.residuals;
      ASSERT_EQ(r.size(), 6u) << log;
      for (std::size_t k = 1; k + 1 < r.size(); ++k)
        EXPECT_LT(r[k], r[k - 1]) << "iteration " << k + 1 << " of step " << step.step;
      EXPECT_EQ(r.back(), r[4]) << "the last iterate is the best one, evaluated again";
    }
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    {
      EXPECT_NE(log.find("too slow a decrease in Newton/maximum iterations: back to iterate 5"), std::string::npos)
        << log;
    }
  std::cout << "slow patch: |R| at each iteration of step 1:";
  for (const double r : accepted.steps[0].residuals)
    std::cout << ' ' << r;
  std::cout << std::endl;
  // the same decrease against a stagnation tolerance far below it: the iteration limit ends the step
  p.output.print_newton         = false;
  p.newton.stagnation_tolerance = 1e-12;
  p.output.folder               = output_folder("slow_below");
  TooStiffTangent slow_below;
  const auto      below = macro::run_quasistatic<2>(p, slow_below, MPI_COMM_WORLD);
  EXPECT_FALSE(below.completed);
  EXPECT_NE(below.message.find("Newton/maximum iterations"), std::string::npos) << below.message;
}

TEST(Newton, UnrelaxedMaterialPointsAreAcceptedOrIteratedAndCutBack)
{
  auto p = quiet_patch(1, 4);
  // The patch strain is about 1.1e-3 at t = 1: one step, unless increments above 3e-4 do not count.
  UnrelaxedAboveAnIncrement accepting(3e-4);
  p.output.print_newton = true;
  const auto [accepted, log] = run_logged(p, accepting);
  p.output.print_newton      = false;
  ASSERT_TRUE(accepted.completed) << accepted.message;
  EXPECT_EQ(accepted.steps.size(), 1u);
  // the log says how many and names one (rank 0 prints)
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    {
      EXPECT_NE(log.find("material points not converged (cell "), std::string::npos) << log;
    }
  p.newton.accept_unrelaxed_points = false;
  p.output.folder                  = output_folder("iterate");
  UnrelaxedAboveAnIncrement iterating(3e-4);
  const auto                iterated = macro::run_quasistatic<2>(p, iterating, MPI_COMM_WORLD);
  ASSERT_TRUE(iterated.completed) << iterated.message;
  EXPECT_GE(iterated.steps.size(), 4u); // dt <= 0.27 for increments below 3e-4
  EXPECT_GT(iterated.steps.front().cutbacks, 0u);
  EXPECT_NEAR(iterated.final_time, 1.0, 1e-12);
  EXPECT_NEAR(iterated.average_stress[0], accepted.average_stress[0], 1e-9 * std::abs(accepted.average_stress[0]));
  // with no cutback allowed the stop names the cause
  p.time.maximum_cutbacks = 0;
  p.output.folder         = output_folder("stop");
  UnrelaxedAboveAnIncrement stopping(3e-4);
  const auto                stopped = macro::run_quasistatic<2>(p, stopping, MPI_COMM_WORLD);
  EXPECT_FALSE(stopped.completed);
  EXPECT_NE(stopped.message.find("not converged material points = iterate"), std::string::npos) << stopped.message;
}

TEST(Newton, ThePredictorCarriesTheNeumannIncrement)
{
  // Linear elasticity under a traction and a pressure that grow in time: the predictor (tangent
  // applied to the load increment f_ext(t_n+1) - f_ext(t_n)) is the exact step, one iteration each.
  const std::string text = "set dimension = 2\n"
                           "subsection Geometry\n set type = box\n set upper corner = 2, 1\n set subdivisions = 4, 2\nend\n"
                           "subsection Boundary conditions\n"
                           " subsection Boundary 1\n  set boundary id = 0\n  set type = displacement\n  set function = 0; 0\n end\n"
                           " subsection Boundary 2\n  set boundary id = 1\n  set type = traction\n  set function = 1e6*t; 2e5*t*t\n end\n"
                           " subsection Boundary 3\n  set boundary id = 3\n  set type = pressure\n  set function = 3e5*t\n end\n"
                           "end\n"
                           "subsection Time\n set end time = 1\n set initial step = 0.25\n set maximum step = 0.25\nend\n"
                           "subsection Newton\n set residual tolerance = 1e-10\n set displacement tolerance = 1e-6\nend\n"
                           "subsection Material\n set model = linear elastic\n set Young's modulus = 1e9\n set Poisson's ratio = 0.25\nend\n"
                           "subsection Output\n set folder = " + output_folder("") +
                           "\n set fields = false\n set print newton iterations = false\nend\n";
  auto       p        = parse(text);
  auto       material = p.material.create<2>(MPI_COMM_WORLD);
  const auto summary  = macro::run_quasistatic<2>(p, *material, MPI_COMM_WORLD);
  ASSERT_TRUE(summary.completed) << summary.message;
  ASSERT_EQ(summary.steps.size(), 4u);
  for (const auto &step : summary.steps)
    EXPECT_EQ(step.iterations, 1u) << "step " << step.step;
  // and the load is carried: the support's x reaction balances the traction on the 1 m edge
  EXPECT_NEAR(summary.reactions.at(0)[0], -1e6, 1e-6 * 1e6);
}

TEST(Newton, CutbackThenGrowthAndACleanStop)
{
  auto p = plastic_plate();
  p.output.write_fields      = true;
  p.output.print_newton      = false;
  p.newton.residual_tolerance     = 1e-8;
  p.newton.displacement_tolerance = 1e-6;
  p.newton.maximum_iterations     = 5; // the first 0.2 steps need more: they are cut
  p.time.maximum_step             = 1;
  {
    auto       material = p.material.create<2>(MPI_COMM_WORLD);
    const auto summary  = macro::run_quasistatic<2>(p, *material, MPI_COMM_WORLD);
    ASSERT_TRUE(summary.completed) << summary.message;
    unsigned int cutbacks = 0;
    for (const auto &s : summary.steps)
      cutbacks += s.cutbacks;
    EXPECT_GT(cutbacks, 0u);
    EXPECT_NEAR(summary.final_time, 1.0, 1e-12);
    EXPECT_LT(summary.steps.size(), 40u);
    bool grown = false; // an easy step lets the next one grow (Time/growth factor)
    for (std::size_t k = 2; k < summary.steps.size(); ++k)
      grown = grown || summary.steps[k].time - summary.steps[k - 1].time >
                         1.01 * (summary.steps[k - 1].time - summary.steps[k - 2].time);
    EXPECT_TRUE(grown);
    // Same end state as the uncut run within the Newton tolerance (path-dependent plasticity, other
    // steps: a loose comparison of the mean stress).
    EXPECT_GT(summary.average_stress[3], 1e5);
  }
  // No cutback allowed: the run stops with a message and the converged state on disk.
  p.time.maximum_cutbacks     = 0;
  p.newton.maximum_iterations = 2;
  p.output.folder             = output_folder("stop");
  auto       material         = p.material.create<2>(MPI_COMM_WORLD);
  const auto summary          = macro::run_quasistatic<2>(p, *material, MPI_COMM_WORLD);
  EXPECT_FALSE(summary.completed);
  EXPECT_NE(summary.message.find("could not be completed"), std::string::npos) << summary.message;
  EXPECT_NE(summary.message.find("Newton did not converge"), std::string::npos) << summary.message;
  EXPECT_NE(read_file(p.output.folder + "/solution.pvd").find("solution-00000.pvtu"), std::string::npos);
  EXPECT_NE(read_file(p.output.folder + "/history.csv").find("step,time,load_factor"), std::string::npos);
}

TEST(BadInput, UnknownBoundaryIdAndBadExpressionsAreNamed)
{
  std::string text = patch_prm(2, 1, output_folder(""));
  auto        p    = parse(replace(text, "set boundary id = 3", "set boundary id = 7"));
  auto        m    = p.material.create<2>(MPI_COMM_WORLD);
  std::string why = fe2dem::testing::input_error_of_run<2>(p, *m);
  EXPECT_FALSE(why.empty()) << "no error for a missing boundary id";
  EXPECT_NE(why.find("boundary id 7"), std::string::npos) << why;
  EXPECT_NE(why.find("0, 1, 2, 3"), std::string::npos) << why;
  p = parse(replace(text, "t*(1e-3*x + 2e-4*y + 1e-4); t*(-3e-4*x + 5e-4*y - 2e-4)\n end\n subsection Boundary 2",
                    "t*(1e-3*x + 2e-4*y + 1e-4; 0\n end\n subsection Boundary 2"));
  why = fe2dem::testing::input_error_of_run<2>(p, *m);
  EXPECT_FALSE(why.empty()) << "no error for an unbalanced parenthesis";
  EXPECT_NE(why.find("boundary id 0"), std::string::npos) << why;
  EXPECT_NE(why.find("function"), std::string::npos) << why;
  EXPECT_THROW(parse(replace(text, "set initial step = 1", "set initial step = 2")), base::InputError);
  EXPECT_THROW(parse(replace(text, "set Poisson's ratio = 0.25", "set Poisson's ratio = 0.5")).material.create<2>(MPI_COMM_WORLD),
               base::InputError);
}

int main(int argc, char **argv)
{
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  ::testing::InitGoogleTest(&argc, argv);
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) != 0)
    {
      auto &listeners = ::testing::UnitTest::GetInstance()->listeners();
      delete listeners.Release(listeners.default_result_printer());
    }
  return RUN_ALL_TESTS();
}
