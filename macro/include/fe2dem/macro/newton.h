// One load step's Newton iteration behind callbacks (the shape of deal.II's step-77): the problem
// evaluates the residual and Jacobian, solves for a correction and measures the correction at the
// material points; this file owns the algorithm: predictor, trust region on the material input,
// backtracking line search, stagnation at the material's noise floor, tangent refresh. No deal.II
// header: a Vector is anything with copies, add(a, v) and l2_norm().
#pragma once

#include <fe2dem/macro/parameters.h>
#include <fe2dem/macro/quasistatic_solver.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

namespace fe2dem::macro
{
  /// What one evaluation of the problem at an iterate reports.
  struct NewtonEvaluation
  {
    bool        failed = false; ///< no usable answer (a material point failed): the step is cut back
    std::string failure;
    double      residual_norm  = 0;
    double      reference_norm = 0; ///< |f_int|: the scale of the relative tolerances
    unsigned    n_not_converged = 0;
    std::string first_not_converged; ///< "cell c, q k" of one of them, for the log
  };

  /// One line of newton.csv and of the progress log.
  struct NewtonIteration
  {
    unsigned int iteration = 0;
    double       residual = 0, reference = 0, correction_norm = 0;
    double       alpha   = 1;  ///< fraction of the correction taken
    double       limited = 1;  ///< the trust region's part of alpha
    std::string  limited_by;   ///< the material point and strain change that set it (empty: not limited)
    unsigned int not_converged = 0;
    std::string  first_not_converged;
    std::string  line_search_failure; ///< a failed evaluation the line search stepped back from (first one)
  };

  template <class Vector>
  struct NewtonProblem
  {
    /// R(u) and, with_jacobian, J(u). `predictor`: the step's first evaluation at the converged state,
    /// whose right-hand side is the load increment and whose constraints carry the Dirichlet increment.
    std::function<NewtonEvaluation(const Vector &u, bool with_jacobian, bool predictor)> evaluate;
    /// du from the last evaluation's Jacobian and residual, with the predictor's constraints or the
    /// corrections' (homogeneous) ones; throws std::exception when the linear solver fails.
    std::function<void(Vector &du, bool predictor)> solve;
    /// The largest change of the material input that du makes, and where (for the trust region).
    std::function<std::pair<double, std::string>(const Vector &du)> largest_input_change;
    /// The next evaluation with a Jacobian computes the material tangents afresh.
    std::function<void()> refresh_tangents;
    std::function<void(const NewtonIteration &)> log_iteration;
    std::function<void(const std::string &)>     note; ///< a line of the progress log
    /// The norm of the displacement test |du| <= tol |u| (empty: l2_norm()); a mixed element measures
    /// its displacement dofs only.
    std::function<double(const Vector &)> displacement_norm;
    double norm_of(const Vector &v) const { return displacement_norm ? displacement_norm(v) : v.l2_norm(); }
  };

  /// Drives u from the converged state of the last step (its value on entry) to the equilibrium of
  /// the new load. Fills record (iterations, residuals, stagnated, tangent refreshes); false, with the
  /// reason in failure, when the step has to be cut back.
  template <class Vector>
  bool solve_load_step(const NewtonParameters &np, const NewtonProblem<Vector> &problem, Vector &u, StepRecord &record,
                       std::string &failure)
  {
    Vector du = u, u_try = u;
    auto   log_iteration = [&](const NewtonIteration &i) {
      record.residuals.push_back(i.residual);
      problem.log_iteration(i);
    };

    // Predictor: the tangent at the converged state applied to the load increment only. The residual
    // left by the last step is for the corrections, which the trust region limits: K^-1 of it is
    // large where the tangent is soft (past the peak), and nothing would limit it here.
    NewtonEvaluation res = problem.evaluate(u, true, true);
    if (res.failed)
      {
        failure = res.failure;
        return false;
      }
    unsigned int last_not_converged = 0;
    record.tangent_refreshes        = 0;
    // the trust-region radius in the strain norm, adapted by the ratio test of Nocedal & Wright 2006,
    // Alg. 4.1, with the model |R(u + a du)| = (1 - a) |R(u)| of a Newton correction
    const double radius_start = np.maximum_strain_correction;
    double       radius       = radius_start;
    // the iterate of least relative residual that passed the displacement and point tests: where a
    // stagnated step goes back to (the material answers a strain from its committed state alone)
    Vector       u_best        = u;
    double       best_relative = std::numeric_limits<double>::infinity();
    unsigned int best_it       = 0;
    // Accepts the best iterate, evaluated again, as the step's stagnated end (after iteration `it`).
    auto back_to_best = [&](unsigned int it, const char *why) {
      Vector back = u_best;
      back.add(-1.0, u);
      u   = u_best;
      res = problem.evaluate(u, false, false);
      if (res.failed)
        {
          failure = res.failure;
          return false;
        }
      record.iterations = it + 1;
      NewtonIteration line;
      line.iteration           = it + 1;
      line.residual            = res.residual_norm;
      line.reference           = res.reference_norm;
      line.correction_norm     = problem.norm_of(back);
      line.not_converged       = res.n_not_converged;
      line.first_not_converged = res.first_not_converged;
      log_iteration(line);
      record.stagnated = true;
      problem.note(std::string("    ") + why + ": back to iterate " + std::to_string(best_it) +
                   ", accepted within Newton/stagnation tolerance");
      return true;
    };
    for (unsigned int it = 1; it <= np.maximum_iterations; ++it)
      {
        try
          {
            problem.solve(du, it == 1);
          }
        catch (const std::exception &e)
          {
            failure = std::string("linear solver failed: ") + e.what();
            return false;
          }
        const double previous = res.residual_norm;
        double       alpha    = 1;
        std::string  limited_by;
        if (it > 1 && radius > 0)
          {
            // Trust region on the material input (Nocedal & Wright 2006, Ch. 4, here in the strain norm).
            const auto [largest, where] = problem.largest_input_change(du);
            if (largest > radius)
              {
                alpha = radius / largest;
                std::ostringstream why;
                why << where << ": |d strain| " << std::scientific << std::setprecision(2) << largest;
                limited_by = why.str();
              }
          }
        const double alpha_limited = alpha;
        bool         decreased     = false;
        std::string  line_search_failure;
        for (unsigned int ls = 0;; ++ls)
          {
            u_try = u;
            u_try.add(alpha, du);
            res = problem.evaluate(u_try, true, false);
            // Backtracking (predictor excluded: it carries the boundary increment): accept a
            // correction that decreases |R|, else halve it (Nocedal & Wright 2006, Sec. 3.1).
            decreased = !res.failed && std::isfinite(res.residual_norm) && res.residual_norm < previous;
            if (it == 1 || decreased || ls >= np.line_search_steps)
              break;
            if (res.failed && line_search_failure.empty()) // stepped back from: said in the log
              line_search_failure = res.failure;
            alpha *= 0.5;
          }
        if (res.failed)
          {
            failure = res.failure;
            return false;
          }
        // achieved over predicted decrease (the ratio test of the trust region and of the tangent refresh)
        const double rho = (previous - res.residual_norm) / (alpha * previous);
        if (it > 1 && alpha_limited < 1 && np.strain_correction_growth > 1)
          {
            const double g = np.strain_correction_growth;
            if (alpha == alpha_limited && rho >= 0.5)
              radius = std::min(radius * g, 4.0 * radius_start);
            else if (alpha < alpha_limited || rho < 0.25)
              radius = std::max(radius / g, radius_start / 16.0);
          }
        u                      = u_try;
        const double du_norm   = alpha * problem.norm_of(du);
        const double u_norm    = problem.norm_of(u);
        const double reference = res.reference_norm;
        record.iterations      = it;
        log_iteration(NewtonIteration{it, res.residual_norm, reference, du_norm, alpha, alpha_limited, limited_by,
                                      res.n_not_converged, res.first_not_converged, line_search_failure});
        if (!std::isfinite(res.residual_norm))
          {
            failure = "the residual is not finite";
            return false;
          }
        const double tolerance   = std::max(np.absolute_residual_tolerance, np.residual_tolerance * reference);
        const bool   stagnated   = it > 1 && !decreased && np.stagnation_tolerance > 0 && res.residual_norm > tolerance;
        const bool   residual_ok = res.residual_norm <= tolerance ||
                                 (stagnated && res.residual_norm <= np.stagnation_tolerance * reference);
        const bool increment_ok = it == 1 || du_norm <= np.displacement_tolerance * u_norm;
        const bool points_ok    = np.accept_unrelaxed_points || res.n_not_converged == 0;
        if (increment_ok && points_ok && res.residual_norm < best_relative * reference)
          {
            u_best        = u;
            best_relative = res.residual_norm / reference;
            best_it       = it;
          }
        if (stagnated && !residual_ok && best_relative <= np.stagnation_tolerance)
          {
            // The correction that found no decrease left |R| above the stagnation tolerance, an earlier
            // iterate of this step is within it: accept that one, evaluated again.
            return back_to_best(it, "stagnated at the material's noise floor");
          }
        if (residual_ok && increment_ok && points_ok)
          {
            if (stagnated)
              {
                record.stagnated = true;
                problem.note("    stagnated at the material's noise floor: accepted within Newton/stagnation tolerance");
              }
            return true;
          }
        last_not_converged = res.n_not_converged;
        // A poor correction: the tangent no longer describes the material near u (modified Newton
        // past a peak). Fresh tangents at the accepted iterate; the pool answers the unchanged trial
        // strains from their trial states, so only the tangent work is new (Crisfield 1991, Non-linear
        // Finite Element Analysis of Solids and Structures, vol. 1, sec. 9.2: stiffness reformation).
        if (np.refresh_tangent_on_poor_correction && it > 1 && it < np.maximum_iterations &&
            (alpha < alpha_limited || rho < 0.25))
          {
            problem.refresh_tangents();
            res = problem.evaluate(u, true, false);
            if (res.failed)
              {
                failure = res.failure;
                return false;
              }
            ++record.tangent_refreshes;
            std::ostringstream line;
            line << "    tangents refreshed after a poor correction (decrease " << rho << " of the predicted)";
            problem.note(line.str());
          }
      }
    // Every correction decreased |R|, too little to reach the tolerance in the iterations allowed (past a
    // peak: corrections held at the trust region's smallest radius): the stagnation tolerance applies.
    if (np.stagnation_tolerance > 0 && best_relative <= np.stagnation_tolerance)
      return back_to_best(np.maximum_iterations, "too slow a decrease in Newton/maximum iterations");
    failure = "Newton did not converge in " + std::to_string(np.maximum_iterations) + " iterations (Newton/maximum iterations)";
    if (!np.accept_unrelaxed_points && last_not_converged > 0)
      failure += "; " + std::to_string(last_not_converged) +
                 " material points not converged (Newton/not converged material points = iterate)";
    return false;
  }
} // namespace fe2dem::macro
