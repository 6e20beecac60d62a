// The load-step Newton iteration of macro/newton.h on one-dof problems with known answers: quadratic
// convergence, the trust region's limit on every correction, acceptance at a noise floor, tangent
// refresh after a poor correction, and the failures it reports. No deal.II: a Vector is a double.
#include <fe2dem/macro/newton.h>

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using namespace fe2dem::macro;

namespace
{
  struct Scalar
  {
    double value = 0;
    void   add(double a, const Scalar &v) { value += a * v.value; }
    double l2_norm() const { return std::abs(value); }
  };

  /// A hardening spring f_int(u) = u + u^3 under the load f_ext = 2 (equilibrium u = 1), with an
  /// optional floor under the reported |R| (the noise of a relaxed RVE) and a modified-Newton
  /// Jacobian that is only updated at the predictor and on refresh.
  struct Spring
  {
    double       load = 2, floor = 0;
    bool         modified = false, refresh_next = false;
    double       jacobian = 1, residual = 0;
    unsigned int evaluations = 0;
    std::vector<NewtonIteration> log;

    static double f_int(double u) { return u + u * u * u; }
    NewtonProblem<Scalar> problem()
    {
      NewtonProblem<Scalar> p;
      p.evaluate = [this](const Scalar &u, bool with_jacobian, bool predictor) {
        ++evaluations;
        residual = load - f_int(u.value);
        if (with_jacobian && (!modified || predictor || refresh_next))
          jacobian = 1 + 3 * u.value * u.value, refresh_next = false;
        NewtonEvaluation e;
        e.residual_norm  = std::abs(residual) + floor * (1 + 0.25 * std::cos(u.value));
        e.reference_norm = std::abs(f_int(u.value));
        return e;
      };
      p.solve                = [this](Scalar &du, bool) { du.value = residual / jacobian; };
      p.largest_input_change = [](const Scalar &du) { return std::make_pair(du.l2_norm(), std::string("the spring")); };
      p.refresh_tangents     = [this] { refresh_next = true; };
      p.log_iteration        = [this](const NewtonIteration &i) { log.push_back(i); };
      p.note                 = [](const std::string &) {};
      return p;
    }
  };

  NewtonParameters tight()
  {
    NewtonParameters np;
    np.maximum_iterations     = 30;
    np.residual_tolerance     = 1e-13;
    np.displacement_tolerance = 1e-6;
    return np;
  }
} // namespace

TEST(NewtonLoadStep, ConvergesQuadraticallyOnASmoothProblem)
{
  Spring      spring;
  Scalar      u{0.0};
  StepRecord  record;
  std::string failure;
  ASSERT_TRUE(solve_load_step(tight(), spring.problem(), u, record, failure)) << failure;
  EXPECT_NEAR(u.value, 1.0, 1e-13);
  EXPECT_FALSE(record.stagnated);
  ASSERT_EQ(record.residuals.size(), record.iterations);
  ASSERT_GE(record.residuals.size(), 4u);
  // |R_k+1| ~ C |R_k|^2 near the solution: the order estimate of the last three residuals
  const auto  &r     = record.residuals;
  const size_t n     = r.size();
  const double order = std::log(r[n - 2] / r[n - 3]) / std::log(r[n - 3] / r[n - 4]);
  EXPECT_GT(order, 1.7) << r[n - 4] << ' ' << r[n - 3] << ' ' << r[n - 2];
}

TEST(NewtonLoadStep, TheTrustRegionLimitsEveryCorrectionAfterThePredictor)
{
  Spring           spring;
  // the predictor's tangent (1 at u = 0) overshoots to u = 2; the way back to u = 1 is limited
  NewtonParameters np = tight();
  np.maximum_strain_correction = 0.2;
  Scalar      u{0.0};
  StepRecord  record;
  std::string failure;
  ASSERT_TRUE(solve_load_step(np, spring.problem(), u, record, failure)) << failure;
  EXPECT_NEAR(u.value, 1.0, 1e-12);
  EXPECT_GE(record.iterations, 6u);
  bool limited = false;
  for (std::size_t k = 1; k < spring.log.size(); ++k)
    {
      EXPECT_LE(spring.log[k].correction_norm, 0.2 * (1 + 1e-12)) << "iteration " << spring.log[k].iteration;
      limited = limited || spring.log[k].limited < 1;
    }
  EXPECT_TRUE(limited);
  EXPECT_EQ(spring.log[1].limited_by.rfind("the spring: |d strain|", 0), 0u) << spring.log[1].limited_by;
}

TEST(NewtonLoadStep, AcceptsAStagnatedStepAtTheNoiseFloorOnlyWithinTheStagnationTolerance)
{
  Spring spring;
  spring.floor = 1e-6; // |R| cannot go below 1e-6 * (1 +- 0.25): a relaxed RVE's noise
  NewtonParameters np = tight();
  np.stagnation_tolerance = 1e-5;
  Scalar      u{0.0};
  StepRecord  record;
  std::string failure;
  ASSERT_TRUE(solve_load_step(np, spring.problem(), u, record, failure)) << failure;
  EXPECT_TRUE(record.stagnated);
  EXPECT_NEAR(u.value, 1.0, 1e-6);

  Spring noisy;
  noisy.floor = 1e-6;
  np.stagnation_tolerance = 1e-8; // below the floor relative to |f_int| = 2
  Scalar v{0.0};
  StepRecord again;
  EXPECT_FALSE(solve_load_step(np, noisy.problem(), v, again, failure));
  EXPECT_NE(failure.find("Newton/maximum iterations"), std::string::npos) << failure;
}

TEST(NewtonLoadStep, RefreshesAStaleTangentAfterAPoorCorrection)
{
  NewtonParameters np = tight();
  np.refresh_tangent_on_poor_correction = true;
  Spring spring;
  spring.modified = true;
  spring.load     = 10; // u = 2: the predictor's tangent (1 at u = 0) is far too soft
  Scalar      u{0.0};
  StepRecord  record;
  std::string failure;
  ASSERT_TRUE(solve_load_step(np, spring.problem(), u, record, failure)) << failure;
  EXPECT_NEAR(u.value, 2.0, 1e-12);
  EXPECT_GE(record.tangent_refreshes, 1u);
}

TEST(NewtonLoadStep, ReportsAFailedEvaluationAndAFailedLinearSolve)
{
  Spring spring;
  auto   problem   = spring.problem();
  auto   evaluate  = problem.evaluate;
  int    calls     = 0;
  problem.evaluate = [&](const Scalar &u, bool j, bool p) {
    auto e = evaluate(u, j, p);
    if (++calls >= 3) // from the first correction on, and in every line-search retry
      e.failed = true, e.failure = "cell 4, q 1: the RVE came apart";
    return e;
  };
  Scalar      u{0.0};
  StepRecord  record;
  std::string failure;
  EXPECT_FALSE(solve_load_step(tight(), problem, u, record, failure));
  EXPECT_EQ(failure, "cell 4, q 1: the RVE came apart");

  auto broken  = spring.problem();
  broken.solve = [](Scalar &, bool) { throw std::runtime_error("singular matrix"); };
  u            = Scalar{0.0};
  EXPECT_FALSE(solve_load_step(tight(), broken, u, record, failure));
  EXPECT_EQ(failure, "linear solver failed: singular matrix");
}
