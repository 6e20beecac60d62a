// Checkpoint write and restore of the two-scale state (the file format: coupling/checkpoint.h).
// (part of quasistatic_solver.impl.h: the class is declared there)
#pragma once

#include "quasistatic_solver.impl.h"

namespace fe2dem::macro
{
  namespace internal
  {
    template <int dim>
    std::string QuasistaticSolver<dim>::write_checkpoint_file(unsigned int step, double time, double step_size)
    {
      TimerOutput::Scope scope(timer, "checkpoint");
      CheckpointData     d;
      d.dimension            = dim;
      d.step                 = step;
      d.time                 = time;
      d.step_size            = step_size;
      d.wall_time            = wall();
      d.n_ranks              = Utilities::MPI::n_mpi_processes(comm);
      d.material             = coupling::checkpoint_material_name<dim>(material);
      d.history_header       = history_header;
      d.history_rows         = history_rows;
      d.newton_rows          = newton_rows;
      d.pvd_records          = pvd_records;
      d.output_folder        = prm.output.folder;
      d.values_per_cell      = fe.n_dofs_per_cell();
      d.coordinates_per_cell = GeometryInfo<dim>::vertices_per_cell * dim;
      ghosted                = u_n;
      std::vector<types::global_dof_index> dofs(fe.n_dofs_per_cell());
      for (const auto &cell : dof_handler.active_cell_iterators())
        if (cell->is_locally_owned())
          {
            d.cell_keys.push_back(cell_key<dim>(cell->id()));
            cell->get_dof_indices(dofs);
            for (const auto dof : dofs)
              d.cell_values.push_back(ghosted(dof));
            for (const unsigned int v : cell->vertex_indices())
              for (unsigned int c = 0; c < dim; ++c)
                d.cell_coordinates.push_back(cell->vertex(v)[c]);
          }
      const std::string path = prm.output.folder + "/checkpoint-" + Utilities::int_to_string(step, 5) + ".h5";
      coupling::write_checkpoint<dim>(comm, path, d, material);
      if (std::find(checkpoints_written.begin(), checkpoints_written.end(), path) == checkpoints_written.end())
        checkpoints_written.push_back(path);
      while (prm.output.checkpoints_kept > 0 && checkpoints_written.size() > prm.output.checkpoints_kept)
        {
          if (Utilities::MPI::this_mpi_process(comm) == 0)
            std::remove(checkpoints_written.front().c_str());
          checkpoints_written.erase(checkpoints_written.begin());
        }
      pcout << "  checkpoint written: " << path << std::endl;
      return path;
    }

    template <int dim>
    void QuasistaticSolver<dim>::restore(const Restart &restart, unsigned int &step, double &time, double &step_size)
    {
      const std::string   &path  = restart.file;
      const CheckpointData d     = coupling::read_checkpoint<dim>(comm, path, material);
      const std::string    where = "--restart " + path + ": ";
      if (!d.parameter_differences.empty() && !restart.accept_checkpoint_parameters)
        throw InputError(where + "the prm's DEM RVE parameters differ from those the checkpoint's RVEs carry: " +
                         d.parameter_differences + ". Set them as in the checkpoint, or add "
                         "--accept-checkpoint-parameters to go on with the checkpoint's values");
      if (!d.parameter_differences.empty())
        pcout << "  --accept-checkpoint-parameters: the RVEs go on with the checkpoint's parameters, not the prm's: "
              << d.parameter_differences << std::endl;
      if (d.cell_keys.size() != triangulation.n_global_active_cells())
        throw InputError(where + "the checkpoint has " + std::to_string(d.cell_keys.size()) + " cells, the mesh of the prm " +
                         std::to_string(triangulation.n_global_active_cells()) + " (Geometry or refinements changed?)");
      if (d.values_per_cell != fe.n_dofs_per_cell())
        throw InputError(where + "the checkpoint has " + std::to_string(d.values_per_cell) +
                         " displacement dofs per cell, this discretization " + std::to_string(fe.n_dofs_per_cell()) +
                         " (Discretization/degree changed?)");
      std::unordered_map<std::uint64_t, std::size_t> index;
      for (std::size_t k = 0; k < d.cell_keys.size(); ++k)
        index[d.cell_keys[k]] = k;
      std::string                          mismatch;
      std::vector<types::global_dof_index> dofs(fe.n_dofs_per_cell());
      for (const auto &cell : dof_handler.active_cell_iterators())
        if (cell->is_locally_owned() && mismatch.empty())
          {
            const auto it = index.find(cell_key<dim>(cell->id()));
            if (it == index.end())
              {
                mismatch = "a cell of the mesh is not in the checkpoint";
                break;
              }
            const double *x = d.cell_coordinates.data() + it->second * d.coordinates_per_cell;
            for (const unsigned int v : cell->vertex_indices())
              for (unsigned int c = 0; c < dim; ++c)
                if (std::abs(cell->vertex(v)[c] - x[v * dim + c]) > 1e-10 * cell->diameter())
                  mismatch = "the cell at " + Utilities::to_string(cell->center()[0]) + ", " +
                             Utilities::to_string(cell->center()[1]) + " has other vertices in the checkpoint";
            cell->get_dof_indices(dofs);
            const double *values = d.cell_values.data() + it->second * d.values_per_cell;
            for (unsigned int i = 0; i < dofs.size(); ++i)
              if (owned.is_element(dofs[i]))
                u_n(dofs[i]) = values[i];
          }
      u_n.compress(VectorOperation::insert);
      const auto mismatches = Utilities::MPI::all_gather(comm, mismatch);
      for (const auto &m : mismatches)
        if (!m.empty())
          throw InputError(where + m + " (the Geometry of the prm is not that of the checkpoint)");
      u              = u_n;
      step           = d.step;
      time           = d.time;
      step_size      = d.step_size;
      history_header = d.history_header;
      history_rows   = d.history_rows;
      newton_rows    = d.newton_rows;
      pvd_records    = d.pvd_records;
      wall_before_restart = d.wall_time;
      start               = std::chrono::steady_clock::now();
      write_history_files();
      if (prm.output.write_fields && !pvd_records.empty())
        write_pvd();
      namespace fs = std::filesystem;
      std::error_code same_error;
      if (!pvd_records.empty() && !d.output_folder.empty() && !fs::equivalent(d.output_folder, prm.output.folder, same_error))
        pcout << "  note: the fields of steps up to " << d.step << " stay in " << d.output_folder
              << "/ (solution.pvd here lists them by name)" << std::endl;
      pcout << "  restarted from " << path << " (written on " << d.n_ranks << " ranks): step " << step << ", t = " << time
            << ", next dt = " << step_size << std::endl;
    }

  } // namespace internal
} // namespace fe2dem::macro
