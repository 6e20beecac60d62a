// One load step's Newton iteration: the linear solve, the strain change of a correction, and the
// callbacks through which macro/newton.h (trust region, line search, stagnation) sees this solver.
// (part of quasistatic_solver.impl.h: the class is declared there)
#pragma once

#include "quasistatic_solver.impl.h"

#include <fe2dem/macro/newton.h>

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
          SolverControl control(1, 0);
          // the second-gradient saddle point (a zero multiplier block): MUMPS's symmetric-indefinite
          // pivoting; KLU's partial pivoting loses accuracy and fills in on it
          TrilinosWrappers::SolverDirect solver(
            control, TrilinosWrappers::SolverDirect::AdditionalData(false, second_gradient > 0 ? "Amesos_Mumps" : "Amesos_Klu"));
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
            std::vector<double> norms;
            if (prm.discretization.finite_strain) // the change of H = Grad u
              {
                std::vector<coupling::Tensor2<dim>> inputs;
                point_inputs(fe_values, inputs);
                for (const auto &h : inputs)
                  norms.push_back(std::sqrt(std::inner_product(h.begin(), h.end(), h.begin(), 0.0)));
              }
            else
              {
                point_strains(fe_values, strains);
                for (const auto &e : strains)
                  norms.push_back(e.norm());
              }
            for (const double norm : norms)
              {
                if (norm > largest)
                  {
                    largest   = norm;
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
      newton_rows.reserve(newton_rows.size() + prm.newton.maximum_iterations);
      NewtonProblem<LA> problem;
      problem.evaluate = [&](const LA &at, bool with_jacobian, bool predictor) {
        const Assembly a = predictor ? assemble(at, constraints_step, with_jacobian, t_new, t_old)
                                     : assemble(at, constraints_hom, with_jacobian, t_new);
        NewtonEvaluation e;
        e.failed              = a.failed;
        e.failure             = a.failure;
        e.residual_norm       = a.residual_norm;
        e.reference_norm      = f_internal.l2_norm();
        e.n_not_converged     = a.n_not_converged;
        e.first_not_converged = a.first_not_converged;
        return e;
      };
      problem.solve = [&](LA &du, bool predictor) {
        solve_linear(du);
        (predictor ? constraints_step : constraints_hom).distribute(du);
      };
      problem.largest_input_change = [&](const LA &du) { return largest_strain_of(du); };
      problem.refresh_tangents     = [&] { material.refresh_tangents(); };
      if (fe.n_components() > dim) // psi and lambda have other units: the displacement test measures u
        problem.displacement_norm = [&](const LA &v) {
          double sum = 0;
          for (const auto dof : displacement_dofs)
            sum += v(dof) * v(dof);
          return std::sqrt(Utilities::MPI::sum(sum, comm));
        };
      problem.note                 = [&](const std::string &line) { pcout << line << std::endl; };
      problem.log_iteration        = [&](const NewtonIteration &i) {
        const double relative = i.reference > 0 ? i.residual / i.reference : 0.0;
        std::ostringstream row;
        using base::round_trip;
        row << record.step << ',' << record.cutbacks << ',' << i.iteration << ',' << round_trip(i.residual) << ','
            << round_trip(relative) << ',' << round_trip(i.correction_norm) << ',' << round_trip(i.alpha) << ','
            << i.not_converged;
        newton_rows.push_back(row.str());
        if (prm.output.print_newton)
          pcout << "    newton " << std::setw(2) << i.iteration << ": |R| = " << std::scientific << std::setprecision(3)
                << i.residual << " (rel " << relative << "), |du| = " << i.correction_norm
                << (i.limited < 1 ? ", trust region " + std::to_string(i.limited) + " (" + i.limited_by + ")" : std::string())
                << (i.alpha < i.limited ? ", line search " + std::to_string(i.alpha / i.limited) : std::string())
                << (i.line_search_failure.empty() ? std::string() : " (stepped back from " + i.line_search_failure + ")")
                << std::defaultfloat
                << (i.not_converged ? ", " + std::to_string(i.not_converged) + " material points not converged (" +
                                        i.first_not_converged + (i.not_converged > 1 ? ", ..." : "") + ")"
                                    : "")
                << std::endl;
      };
      // The predictor starts from the converged state with the step's Dirichlet increment.
      make_step_constraints(t_new);
      u = u_n;
      return solve_load_step(prm.newton, problem, u, record, failure);
    }

  } // namespace internal
} // namespace fe2dem::macro
