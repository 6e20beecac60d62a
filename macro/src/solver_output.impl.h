// Output: reactions, history.csv and newton.csv, the pvd/pvtu fields, the run summary.
// (part of quasistatic_solver.impl.h: the class is declared there)
#pragma once

#include "quasistatic_solver.impl.h"

namespace fe2dem::macro
{
  namespace internal
  {
    template <int dim>
    double QuasistaticSolver<dim>::distance_to_exact(const LA &v, double time, VectorTools::NormType norm)
    {
      ghosted = v;
      exact->set_time(time);
      Vector<float>     cell_errors(triangulation.n_active_cells());
      const QGauss<dim> q(fe.degree + 2);
      if (fe.n_components() > dim) // the displacement's error only
        {
          const ComponentSelectFunction<dim> u_only(std::make_pair(0u, static_cast<unsigned int>(dim)), fe.n_components());
          VectorTools::integrate_difference(mapping, dof_handler, ghosted, DisplacementPart<dim>(*exact, fe.n_components()),
                                            cell_errors, q, norm, &u_only);
        }
      else
        VectorTools::integrate_difference(mapping, dof_handler, ghosted, *exact, cell_errors, q, norm);
      return VectorTools::compute_global_error(triangulation, cell_errors, norm);
    }

    template <int dim>
    std::vector<double> QuasistaticSolver<dim>::reactions_of(int boundary_id)
    {
      std::vector<double> r(dim, 0.0);
      for (const auto &d : dirichlet)
        if (d.id == boundary_id)
          for (unsigned int c = 0; c < dim; ++c)
            for (const auto dof : d.component_dofs[c])
              r[c] += f_reaction(dof); // the support's force on the body balances f_int - f_ext
      for (auto &x : r)
        x = Utilities::MPI::sum(x, comm);
      return r;
    }

    template <int dim>
    std::vector<double> QuasistaticSolver<dim>::edge_force_of(const Neumann &boundary)
    {
      std::vector<double> r(dim, 0.0);
      for (unsigned int c = 0; c < dim; ++c)
        for (const auto dof : boundary.component_dofs[c])
          r[c] += f_internal(dof);
      for (auto &x : r)
        x = Utilities::MPI::sum(x, comm);
      return r;
    }

    template <int dim>
    void QuasistaticSolver<dim>::record_step(const StepRecord &record, double wall_time)
    {
      std::vector<int> ids;
      for (const auto &d : dirichlet)
        if (std::find(ids.begin(), ids.end(), d.id) == ids.end())
          ids.push_back(d.id);
      std::ostringstream row, header;
      header << "step,time,load_factor,newton_iterations,residual,cutbacks";
      using base::round_trip; // every number in the fewest digits that read back to it
      row << record.step << ',' << round_trip(record.time) << ',' << round_trip(record.time / prm.time.end_time) << ','
          << record.iterations << ',' << round_trip(record.residuals.empty() ? 0.0 : record.residuals.back()) << ','
          << record.cutbacks;
      for (int id : ids)
        {
          const auto r = reactions_of(id);
          for (unsigned int c = 0; c < dim; ++c)
            {
              header << ",reaction_" << id << '_' << axis_name(c);
              row << ',' << round_trip(r[c]);
            }
        }
      std::vector<int> loaded; // one column set per boundary id
      for (const auto &n : neumann)
        if (std::find(loaded.begin(), loaded.end(), n.id) == loaded.end())
          {
          loaded.push_back(n.id);
          const auto r = edge_force_of(n);
          for (unsigned int c = 0; c < dim; ++c)
            {
              header << ",edge_force_" << n.id << '_' << axis_name(c);
              row << ',' << round_trip(r[c]);
            }
          }
      for (const auto &[i, j] : symmetric_components<dim>())
        {
          header << ",stress_" << axis_name(i) << axis_name(j);
          row << ',' << round_trip(average_stress[coupling::index2<dim>(i, j)]);
        }
      for (const auto &[i, j] : symmetric_components<dim>())
        {
          header << ",strain_" << axis_name(i) << axis_name(j);
          row << ',' << round_trip(average_strain[coupling::index2<dim>(i, j)]);
        }
      if (exact)
        {
          const double l2 = distance_to_exact(u, record.time, VectorTools::L2_norm);
          const double h1 = distance_to_exact(u, record.time, VectorTools::H1_seminorm);
          header << ",error_l2,error_h1";
          row << ',' << round_trip(l2) << ',' << round_trip(h1);
        }
      // Volume averages of the material's diagnostics (committed states).
      {
        const auto          names = material.diagnostic_names();
        std::vector<double> diag;
        material.diagnostics(point_ids, diag);
        std::vector<double> sums(names.size() + 1, 0.0);
        for (std::size_t k = 0; k < point_ids.size(); ++k)
          {
            for (std::size_t f = 0; f < names.size(); ++f)
              sums[f] += point_weights[k] * diag[k * names.size() + f];
            sums.back() += point_weights[k];
          }
        Utilities::MPI::sum(sums, comm, sums);
        for (std::size_t f = 0; f < names.size(); ++f)
          {
            header << ",mean_" << names[f];
            row << ',' << round_trip(sums.back() > 0 ? sums[f] / sums.back() : 0.0);
          }
      }
      last_statistics = material.step_statistics();
      for (const auto &[name, value] : last_statistics)
        {
          header << ',' << name;
          row << ',' << round_trip(value);
        }
      header << ",wall_time";
      row << ',' << round_trip(wall_time);
      history_header = header.str();
      history_rows.push_back(row.str());
      write_history_files();
    }

    template <int dim>
    void QuasistaticSolver<dim>::write_history_files()
    {
      if (Utilities::MPI::this_mpi_process(comm) != 0)
        return;
      std::ostringstream h, n;
      h << history_header << '\n';
      for (const auto &r : history_rows)
        h << r << '\n';
      base::write_file_atomically(prm.output.folder + "/history.csv", h.str());
      n << "step,cutback,iteration,residual,relative_residual,correction_norm,line_search,material_not_converged\n";
      for (const auto &r : newton_rows)
        n << r << '\n';
      base::write_file_atomically(prm.output.folder + "/newton.csv", n.str());
    }

    template <int dim>
    void QuasistaticSolver<dim>::write_pvd()
    {
      if (Utilities::MPI::this_mpi_process(comm) != 0)
        return;
      std::ostringstream pvd;
      DataOutBase::write_pvd_record(pvd, pvd_records);
      base::write_file_atomically(prm.output.folder + "/solution.pvd", pvd.str());
    }

    template <int dim>
    void QuasistaticSolver<dim>::write_fields(unsigned int step, double time)
    {
      TimerOutput::Scope scope(timer, "output");
      ghosted = u;
      DataOut<dim> data_out;
      data_out.attach_dof_handler(dof_handler);
      std::vector<std::string> names(dim, "displacement");
      std::vector<DataComponentInterpretation::DataComponentInterpretation> interpretation(
        dim, DataComponentInterpretation::component_is_part_of_vector);
      for (unsigned int c = dim; c < fe.n_components(); ++c) // second gradient: psi_ij, then lambda_ij
        {
          const unsigned int ij = (c - dim) % (dim * dim);
          names.push_back(std::string(c < dim + dim * dim ? "relaxed_gradient_" : "multiplier_") + axis_name(ij / dim) +
                          axis_name(ij % dim));
          interpretation.push_back(DataComponentInterpretation::component_is_scalar);
        }
      data_out.add_data_vector(ghosted, names, DataOut<dim>::type_dof_data, interpretation);

      const auto                 comps = symmetric_components<dim>();
      const unsigned int         n_cells = triangulation.n_active_cells();
      std::vector<Vector<float>> fields;
      std::vector<std::string>   field_names;
      for (const auto &[i, j] : comps)
        {
          Vector<float> s(n_cells), e(n_cells);
          for (const auto &cell : triangulation.active_cell_iterators())
            if (cell->is_locally_owned())
              {
                s[cell->active_cell_index()] = cell_stress[cell->active_cell_index()][coupling::index2<dim>(i, j)];
                e[cell->active_cell_index()] = cell_strain[cell->active_cell_index()][coupling::index2<dim>(i, j)];
              }
          fields.push_back(s);
          field_names.push_back("stress_" + axis_name(i) + axis_name(j));
          fields.push_back(e);
          field_names.push_back("strain_" + axis_name(i) + axis_name(j));
        }
      // Cell averages of the material's diagnostics (committed state).
      const auto          diag_names = material.diagnostic_names();
      std::vector<double> diag;
      material.diagnostics(point_ids, diag);
      const unsigned int n_q = quadrature.size();
      for (std::size_t f = 0; f < diag_names.size(); ++f)
        {
          Vector<float> v(n_cells);
          std::size_t   k = 0;
          for (const auto &cell : triangulation.active_cell_iterators())
            if (cell->is_locally_owned())
              {
                double sum = 0;
                for (unsigned int q = 0; q < n_q; ++q, ++k)
                  sum += diag[k * diag_names.size() + f];
                v[cell->active_cell_index()] = sum / n_q;
              }
          fields.push_back(v);
          field_names.push_back(diag_names[f]);
        }
      Vector<float> subdomain(n_cells);
      subdomain = triangulation.locally_owned_subdomain();
      fields.push_back(subdomain);
      field_names.push_back("subdomain");
      for (std::size_t f = 0; f < fields.size(); ++f)
        data_out.add_data_vector(fields[f], field_names[f], DataOut<dim>::type_cell_data);
      data_out.build_patches(mapping, fe.degree, DataOut<dim>::curved_inner_cells);

      const unsigned int rank = Utilities::MPI::this_mpi_process(comm), n_ranks = Utilities::MPI::n_mpi_processes(comm);
      const std::string  base = "solution-" + Utilities::int_to_string(step, 5);
      auto piece = [&](unsigned int r) { return base + "." + Utilities::int_to_string(r, 4) + ".vtu"; };
      {
        std::ostringstream vtu;
        data_out.write_vtu(vtu);
        base::write_file_atomically(prm.output.folder + "/" + piece(rank), vtu.str());
      }
      MPI_Barrier(comm);
      if (rank == 0)
        {
          std::vector<std::string> pieces;
          for (unsigned int r = 0; r < n_ranks; ++r)
            pieces.push_back(piece(r));
          std::ostringstream pvtu;
          data_out.write_pvtu_record(pvtu, pieces);
          base::write_file_atomically(prm.output.folder + "/" + base + ".pvtu", pvtu.str());
        }
      // Every rank keeps the records: they go into the checkpoints.
      pvd_records.emplace_back(time, base + ".pvtu");
      write_pvd();
    }

    template <int dim>
    void QuasistaticSolver<dim>::finish(RunSummary &summary)
    {
      // The load balance of the whole run: the material-point work of every rank.
      const auto work = Utilities::MPI::all_gather(comm, material.work_seconds());
      const double total = std::accumulate(work.begin(), work.end(), 0.0);
      if (total > 0)
        {
          pcout << "material-point work per rank [s]:";
          for (const double w : work)
            pcout << ' ' << std::fixed << std::setprecision(2) << w;
          pcout << std::defaultfloat << std::setprecision(3) << " (slowest / mean "
                << *std::max_element(work.begin(), work.end()) * work.size() / total << ")" << std::setprecision(6)
                << std::endl;
        }
      summary.n_dofs            = dof_handler.n_dofs();
      summary.n_cells           = triangulation.n_global_active_cells();
      summary.n_material_points = Utilities::MPI::sum<unsigned long long>(point_ids.size(), comm);
      summary.average_stress.assign(average_stress.begin(), average_stress.end());
      summary.average_strain.assign(average_strain.begin(), average_strain.end());
      summary.min_stress.assign(min_stress.begin(), min_stress.end());
      summary.max_stress.assign(max_stress.begin(), max_stress.end());
      for (const auto &d : dirichlet)
        summary.reactions[d.id] = reactions_of(d.id);
      if (exact)
        {
          summary.error_l2      = distance_to_exact(u, summary.final_time, VectorTools::L2_norm);
          summary.error_h1      = distance_to_exact(u, summary.final_time, VectorTools::H1_seminorm);
          summary.exact_l2_norm = distance_to_exact(LA(owned, comm), summary.final_time, VectorTools::L2_norm);
        }
    }

  } // namespace internal
} // namespace fe2dem::macro
