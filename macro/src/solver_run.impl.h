// The load-stepping loop with cutback and growth, and run_quasistatic (the solver's entry point).
// Included by quasistatic_solver_2d.cc and _3d.cc after the phases of the solver.
#pragma once

#include "solver_setup.impl.h"
#include "solver_assembly.impl.h"
#include "solver_newton.impl.h"
#include "solver_output.impl.h"
#include "solver_checkpoint.impl.h"

namespace fe2dem::macro
{
  namespace internal
  {
    template <int dim>
    RunSummary QuasistaticSolver<dim>::run(const Restart &restart)
    {
      const std::string &restart_file = restart.file;
      RunSummary summary;
      const auto &tp = prm.time;
      if (Utilities::MPI::this_mpi_process(comm) == 0)
        base::create_directories(prm.output.folder);
      MPI_Barrier(comm);
      {
        TimerOutput::Scope scope(timer, "setup");
        make_grid();
        setup_system();
      }
      pcout << "fe2dem: " << dim << "D, " << triangulation.n_global_active_cells() << " cells, " << dof_handler.n_dofs()
            << " dofs, " << Utilities::MPI::sum<unsigned long long>(point_ids.size(), comm) << " material points ("
            << material.name() << "), " << Utilities::MPI::n_mpi_processes(comm) << " ranks" << std::endl;

      double       t = 0, dt = tp.initial_step;
      unsigned int step = 0;
      if (!restart_file.empty())
        {
          {
            TimerOutput::Scope scope(timer, "checkpoint");
            restore(restart, step, t, dt);
          }
          // The residual of the restored state: that of its converged step when nothing changed.
          const auto restored = assemble(u_n, constraints_hom, false, t);
          if (restored.failed)
            throw InputError("--restart " + restart_file + ": the restored material state failed: " + restored.failure);
          pcout << "  residual of the restored state |R| = " << restored.residual_norm << std::endl;
          material.step_statistics(); // the restored state is not work of the next step
        }
      else
        {
          // The initial state: stresses of the materials at zero strain and the residual they leave.
          const auto initial = assemble(u_n, constraints_hom, false, 0.0);
          if (initial.failed)
            {
              summary.message = "the initial material state failed: " + initial.failure;
              finish(summary);
              return summary;
            }
          pcout << "  initial residual |R| = " << initial.residual_norm << std::endl;
          StepRecord zero;
          zero.residuals.push_back(initial.residual_norm);
          record_step(zero, wall());
          if (prm.output.write_fields)
            write_fields(0, 0.0);
        }
      summary.last_step = step;

      // Test hook of the one-rank error path (tests/apps/fe2dem_rank_errors.sh): FE2DEM_FAIL_AT="STEP RANK"
      // raises an error on that rank alone as that step starts.
      unsigned int fail_step = 0, fail_rank = 0;
      if (const char *at = std::getenv("FE2DEM_FAIL_AT"); at && std::sscanf(at, "%u %u", &fail_step, &fail_rank) != 2)
        throw InputError(std::string("FE2DEM_FAIL_AT='") + at + "': expected 'STEP RANK'");
      while (t < tp.end_time * (1 - 1e-12))
        {
          StepRecord record;
          record.step = step + 1;
          if (record.step == fail_step && Utilities::MPI::this_mpi_process(comm) == fail_rank)
            throw base::SimulationError("step " + std::to_string(fail_step) + ": the error that FE2DEM_FAIL_AT asks for");
          bool        done = false;
          std::string failure;
          while (!done)
            {
              const double t_new = std::min(t + dt, tp.end_time);
              record.time        = t_new;
              record.residuals.clear();
              pcout << "step " << record.step << ": t = " << t_new << " (load factor " << t_new / tp.end_time
                    << "), dt = " << t_new - t << (record.cutbacks ? " after " + std::to_string(record.cutbacks) + " cutbacks" : "")
                    << std::endl;
              done = newton_step(t, t_new, record, failure);
              if (done)
                break;
              material.rollback();
              u = u_n;
              ++record.cutbacks;
              dt *= tp.cutback_factor;
              pcout << "  step failed: " << failure << std::endl;
              if (record.cutbacks > tp.maximum_cutbacks || dt < tp.minimum_step)
                {
                  std::ostringstream m;
                  m << "step " << record.step << " from t = " << t << " could not be completed after " << record.cutbacks - 1
                    << " cutbacks (last: " << failure << "); the last converged state (t = " << t << ") is written out";
                  summary.message = m.str();
                  // Re-evaluate the converged state so that the written stresses are its own.
                  assemble(u_n, constraints_hom, false, t);
                  if (prm.output.write_fields)
                    write_fields(step, t);
                  if (prm.output.checkpoint_at_end)
                    summary.checkpoint = write_checkpoint_file(step, t, dt);
                  summary.final_time = t;
                  finish(summary);
                  return summary;
                }
              pcout << "  cutting the step to dt = " << dt << std::endl;
            }
          material.commit();
          u_n = u;
          t   = record.time;
          ++step;
          record_step(record, wall());
          summary.steps.push_back(record);
          if (prm.output.write_fields && ((prm.output.every > 0 && step % prm.output.every == 0) || t >= tp.end_time * (1 - 1e-12)))
            write_fields(step, t);
          if (!last_statistics.empty())
            {
              pcout << "  material:";
              for (const auto &[name, value] : last_statistics)
                pcout << ' ' << name << ' ' << value;
              pcout << std::endl;
            }
          const double elapsed = wall();
          pcout << "  converged in " << record.iterations << " iterations"
                << (record.tangent_refreshes == 0 ? std::string()
                    : " (" + std::to_string(record.tangent_refreshes) +
                        (record.tangent_refreshes == 1 ? " tangent refresh)" : " tangent refreshes)"))
                << "; elapsed " << std::fixed << std::setprecision(1)
                << elapsed << " s, estimated " << elapsed * (tp.end_time - t) / t << " s left" << std::defaultfloat
                << std::setprecision(6) << std::endl;
          if (record.iterations <= tp.easy_iterations && record.cutbacks == 0)
            dt = std::min(dt * tp.growth_factor, tp.maximum_step);
          summary.last_step = step;
          if (prm.output.checkpoint_every > 0 && step % prm.output.checkpoint_every == 0)
            summary.checkpoint = write_checkpoint_file(step, t, dt);
        }
      const bool written = prm.output.checkpoint_every > 0 && step % prm.output.checkpoint_every == 0 && !summary.checkpoint.empty();
      if (prm.output.checkpoint_at_end && !written)
        summary.checkpoint = write_checkpoint_file(step, t, dt);
      summary.completed  = true;
      summary.final_time = t;
      finish(summary);
      return summary;
    }
  } // namespace internal

  namespace internal
  {
    template <int dim>
    void QuasistaticSolver<dim>::check()
    {
      make_grid();
      setup_system();
      const auto finite_at = [&](FunctionParser<dim> &f, double time, const Point<dim> &x, const std::string &what) {
        f.set_time(time);
        Vector<double> values(f.n_components);
        f.vector_value(x, values);
        for (unsigned int c = 0; c < values.size(); ++c)
          if (!std::isfinite(values[c]))
            throw InputError(what + ": component " + std::to_string(c + 1) + " is " + std::to_string(values[c]) +
                             " at t = " + Utilities::to_string(time) + ", x = (" + Utilities::to_string(x[0]) + ", ...)");
      };
      // where each function is evaluated: the centre of a face of its boundary that this rank owns (none
      // on this rank: not evaluated here), the point of a point displacement, a cell centre for the exact field
      const auto on_boundary = [&](int id) -> std::optional<Point<dim>> {
        for (const auto &cell : triangulation.active_cell_iterators())
          if (cell->is_locally_owned())
            for (const auto &face : cell->face_iterators())
              if (face->at_boundary() && face->boundary_id() == static_cast<types::boundary_id>(id))
                return face->center();
        return std::nullopt;
      };
      std::optional<Point<dim>> inside;
      for (const auto &cell : triangulation.active_cell_iterators())
        if (cell->is_locally_owned())
          {
            inside = cell->center();
            break;
          }
      std::string failure; // this rank's first, then the lowest rank's on every rank
      try
        {
      for (const double time : {0.0, prm.time.end_time})
        {
          for (auto &d : dirichlet)
            if (const auto x = d.at_point ? std::optional<Point<dim>>(d.point) : on_boundary(d.id))
              finite_at(*d.function, time, *x, "Boundary conditions (boundary id " + std::to_string(d.id) + ")/function");
          for (auto &n : neumann)
            if (const auto x = on_boundary(n.id))
              finite_at(*n.function, time, *x, "Boundary conditions (boundary id " + std::to_string(n.id) + ")/function");
          if (exact && inside)
            finite_at(*exact, time, *inside, "Verification/exact displacement");
        }
        }
      catch (const std::exception &e)
        {
          failure = e.what();
        }
      for (const auto &f : Utilities::MPI::all_gather(comm, failure))
        if (!f.empty())
          throw InputError(f);
    }
  } // namespace internal

  template <int dim>
  void check_quasistatic(const Parameters &parameters, coupling::MaterialEvaluator<dim> &material, MPI_Comm communicator)
  {
    auto solver = std::make_unique<internal::QuasistaticSolver<dim>>(parameters, material, communicator);
    solver->silence_timer();
    try
      {
        solver->check();
      }
    catch (...)
      {
        solver.reset(); // inside the handler: the timer's destructor sees no exception in flight
        throw;
      }
  }

  template <int dim>
  RunSummary run_quasistatic(const Parameters &parameters, coupling::MaterialEvaluator<dim> &material, MPI_Comm communicator,
                             const Restart &restart)
  {
    auto solver = std::make_unique<internal::QuasistaticSolver<dim>>(parameters, material, communicator);
    try
      {
        return solver->run(restart);
      }
    catch (...)
      {
        // Bad input is collective: destroy the solver here, its timer silent, before the message.
        solver->silence_timer();
        solver.reset();
        throw;
      }
  }
} // namespace fe2dem::macro
