// One load step's Newton iteration: linear solve, trust region, line search, stagnation.
// (part of quasistatic_solver.impl.h: the class is declared there)
#pragma once

#include "quasistatic_solver.impl.h"

namespace fe2dem::macro
{
  namespace internal
  {
    template <int dim>
    void QuasistaticSolver<dim>::solve_linear(LA &du)
    {
      TimerOutput::Scope scope(timer, "linear solve");
      du = 0;
      if (prm.linear_solver.type == "direct")
        {
          SolverControl                    control(1, 0);
          TrilinosWrappers::SolverDirect   solver(control);
          solver.solve(system_matrix, du, rhs);
          return;
        }
      TrilinosWrappers::PreconditionAMG                 amg;
      TrilinosWrappers::PreconditionAMG::AdditionalData data;
      data.elliptic              = true;
      data.higher_order_elements = prm.discretization.degree > 1;
      data.smoother_sweeps       = 2;
      data.aggregation_threshold = 0.02;
      std::vector<std::vector<bool>> modes;
      DoFTools::extract_constant_modes(dof_handler, ComponentMask(), modes);
      data.constant_modes = modes;
      amg.initialize(system_matrix, data);
      SolverControl        control(prm.linear_solver.maximum_iterations, prm.linear_solver.relative_tolerance * rhs.l2_norm());
      SolverCG<LA>         cg(control);
      cg.solve(system_matrix, du, rhs, amg);
    }

    template <int dim>
    std::pair<double, std::string> QuasistaticSolver<dim>::largest_strain_of(const LA &du)
    {
      ghosted = du;
      FEValues<dim>                        fe_values(mapping, fe, quadrature, update_gradients | update_JxW_values);
      std::vector<SymmetricTensor<2, dim>> strains(quadrature.size());
      double                               largest = 0;
      std::size_t                          k = 0, k_largest = 0; // cells and points in point_ids order
      for (const auto &cell : dof_handler.active_cell_iterators())
        if (cell->is_locally_owned())
          {
            fe_values.reinit(cell);
            point_strains(fe_values, strains);
            for (const auto &e : strains)
              {
                if (e.norm() > largest)
                  {
                    largest   = e.norm();
                    k_largest = k;
                  }
                ++k;
              }
          }
      const std::string where = point_ids.empty() ? std::string() : coupling::point_name(point_ids[k_largest]);
      // the largest over the ranks, the lowest rank's on a tie
      std::pair<double, std::string> global{-1.0, std::string()};
      for (const auto &local : Utilities::MPI::all_gather(comm, std::make_pair(largest, where)))
        if (local.first > global.first)
          global = local;
      return global;
    }

    template <int dim>
    bool QuasistaticSolver<dim>::newton_step(double t_old, double t_new, StepRecord &record, std::string &failure)
    {
      const auto &np = prm.newton;
      LA          du(owned, comm), u_try(owned, comm);
      newton_rows.reserve(newton_rows.size() + np.maximum_iterations);
      // alpha: the fraction of the correction taken; limited: the trust region's part of it, and limited_by
      // the material point and strain change that set it (empty: not limited)
      auto log_iteration = [&](unsigned int it, double residual, double reference, double du_norm, double alpha,
                               unsigned int not_converged, const std::string &first_not_converged, double limited = 1,
                               const std::string &limited_by = std::string()) {
        record.residuals.push_back(residual);
        std::ostringstream row;
        row << std::setprecision(10) << record.step << ',' << record.cutbacks << ',' << it << ',' << residual << ','
            << (reference > 0 ? residual / reference : 0.0) << ',' << du_norm << ',' << alpha << ',' << not_converged;
        newton_rows.push_back(row.str());
        if (prm.output.print_newton)
          pcout << "    newton " << std::setw(2) << it << ": |R| = " << std::scientific << std::setprecision(3) << residual
                << " (rel " << (reference > 0 ? residual / reference : 0.0) << "), |du| = " << du_norm
                << (limited < 1 ? ", trust region " + std::to_string(limited) + " (" + limited_by + ")" : std::string())
                << (alpha < limited ? ", line search " + std::to_string(alpha / limited) : std::string())
                << std::defaultfloat
                << (not_converged ? ", " + std::to_string(not_converged) + " material points not converged (" +
                                      first_not_converged + (not_converged > 1 ? ", ..." : "") + ")"
                                  : "")
                << std::endl;
      };

      // Predictor: the tangent at the converged state applied to the load increment only (the
      // Dirichlet increment as inhomogeneity, the Neumann increment as right-hand side). The residual
      // left by the last step is for the corrections, which the trust region limits: K^-1 of it is
      // large where the tangent is soft (past the peak), and nothing would limit it here.
      make_step_constraints(t_new);
      u        = u_n;
      auto res = assemble(u, constraints_step, true, t_new, t_old);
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
      LA           u_best(owned, comm);
      double       best_relative = std::numeric_limits<double>::infinity();
      unsigned int best_it       = 0;
      // Accepts the best iterate, evaluated again, as the step's stagnated end (after iteration `it`).
      auto back_to_best = [&](unsigned int it, const char *why) {
        LA back = u_best;
        back.add(-1.0, u);
        u   = u_best;
        res = assemble(u, constraints_hom, false, t_new);
        if (res.failed)
          {
            failure = res.failure;
            return false;
          }
        record.iterations = it + 1;
        log_iteration(it + 1, res.residual_norm, f_internal.l2_norm(), back.l2_norm(), 1.0, res.n_not_converged,
                      res.first_not_converged);
        record.stagnated = true;
        pcout << "    " << why << ": back to iterate " << best_it << ", accepted within Newton/stagnation tolerance"
              << std::endl;
        return true;
      };
      for (unsigned int it = 1; it <= np.maximum_iterations; ++it)
        {
          try
            {
              solve_linear(du);
            }
          catch (const std::exception &e)
            {
              failure = std::string("linear solver failed: ") + e.what();
              return false;
            }
          (it == 1 ? constraints_step : constraints_hom).distribute(du);
          const double previous = res.residual_norm;
          double       alpha    = 1;
          std::string  limited_by;
          if (it > 1 && radius > 0)
            {
              // Trust region on the material input (Nocedal & Wright 2006, Ch. 4, here in the strain norm).
              const auto [largest, where] = largest_strain_of(du);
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
          for (unsigned int ls = 0;; ++ls)
            {
              u_try = u;
              u_try.add(alpha, du);
              res = assemble(u_try, constraints_hom, true, t_new);
              // Backtracking (predictor excluded: it carries the boundary increment): accept a
              // correction that decreases |R|, else halve it (Nocedal & Wright 2006, Sec. 3.1).
              decreased = !res.failed && std::isfinite(res.residual_norm) && res.residual_norm < previous;
              if (it == 1 || decreased || ls >= np.line_search_steps)
                break;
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
              const double g     = np.strain_correction_growth;
              if (alpha == alpha_limited && rho >= 0.5)
                radius = std::min(radius * g, 4.0 * radius_start);
              else if (alpha < alpha_limited || rho < 0.25)
                radius = std::max(radius / g, radius_start / 16.0);
            }
          u                     = u_try;
          const double du_norm  = alpha * du.l2_norm();
          const double u_norm   = u.l2_norm();
          const double reference = f_internal.l2_norm();
          record.iterations     = it;
          log_iteration(it, res.residual_norm, reference, du_norm, alpha, res.n_not_converged, res.first_not_converged,
                        alpha_limited, limited_by);
          if (!std::isfinite(res.residual_norm))
            {
              failure = "the residual is not finite";
              return false;
            }
          const double tolerance = std::max(np.absolute_residual_tolerance, np.residual_tolerance * reference);
          const bool   stagnated = it > 1 && !decreased && np.stagnation_tolerance > 0 && res.residual_norm > tolerance;
          const bool residual_ok = res.residual_norm <= tolerance ||
                                   (stagnated && res.residual_norm <= np.stagnation_tolerance * reference);
          const bool increment_ok = it == 1 || du_norm <= np.displacement_tolerance * u_norm;
          const bool points_ok = np.accept_unrelaxed_points || res.n_not_converged == 0;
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
                  pcout << "    stagnated at the material's noise floor: accepted within Newton/stagnation tolerance"
                        << std::endl;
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
              material.refresh_tangents();
              res = assemble(u, constraints_hom, true, t_new);
              if (res.failed)
                {
                  failure = res.failure;
                  return false;
                }
              ++record.tangent_refreshes;
              pcout << "    tangents refreshed after a poor correction (decrease " << rho << " of the predicted)"
                    << std::endl;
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

  } // namespace internal
} // namespace fe2dem::macro
