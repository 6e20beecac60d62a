// The solver's set-up: mesh, dofs and sparsity, Dirichlet constraints of a step.
// (part of quasistatic_solver.impl.h: the class is declared there)
#pragma once

#include "quasistatic_solver.impl.h"

namespace fe2dem::macro
{
  namespace internal
  {
    template <int dim>
    QuasistaticSolver<dim>::QuasistaticSolver(const Parameters &p, coupling::MaterialEvaluator<dim> &m, MPI_Comm c)
      : prm(p)
      , material(m)
      , comm(c)
      , pcout(std::cout, Utilities::MPI::this_mpi_process(c) == 0)
      , timer(c, pcout, TimerOutput::summary, TimerOutput::wall_times)
      , triangulation(c)
      , element(make_element<dim>(p))
      , fe(*element)
      , second_gradient(p.discretization.second_gradient_modulus)
      , mapping(p.discretization.degree)
      , quadrature(p.discretization.quadrature_points ? p.discretization.quadrature_points : p.discretization.degree + 1)
      , face_quadrature(p.discretization.degree + 1)
      , dof_handler(triangulation)
    {}

    template <int dim>
    void QuasistaticSolver<dim>::make_grid()
    {
      const auto &g = prm.geometry;
      if (g.type == "box")
        {
          Point<dim> lower, upper;
          for (unsigned int d = 0; d < dim; ++d)
            {
              lower[d] = g.lower_corner[d];
              upper[d] = g.upper_corner[d];
            }
          GridGenerator::subdivided_hyper_rectangle(triangulation, g.subdivisions, lower, upper, true);
        }
      else if (g.type == "plate with hole")
        GridGenerator::plate_with_a_hole(triangulation, g.hole_radius, g.plate_half_width, g.plate_padding,
                                         g.plate_padding, g.plate_padding, g.plate_padding, Point<dim>(), 0, 1,
                                         g.thickness, 2, true);
      else
        {
          std::ifstream in(g.mesh_file);
          if (!in)
            throw InputError("Geometry/mesh file: cannot open '" + g.mesh_file + "'");
          GridIn<dim> grid_in;
          grid_in.attach_triangulation(triangulation);
          try
            {
              grid_in.read_msh(in);
            }
          catch (const ExceptionBase &e)
            {
              std::ostringstream s;
              e.print_info(s);
              throw InputError("Geometry/mesh file: cannot read '" + g.mesh_file + "' as a " + std::to_string(dim) +
                               "D Gmsh mesh: " + s.str());
            }
        }
      // periodic faces are matched on the coarse mesh, before refinement (deal.II's step-45)
      for (const unsigned int direction : g.periodic_directions)
        {
          std::vector<GridTools::PeriodicFacePair<typename parallel::distributed::Triangulation<dim>::cell_iterator>> pairs;
          GridTools::collect_periodic_faces(triangulation, 2 * direction, 2 * direction + 1, direction, pairs);
          triangulation.add_periodicity(pairs);
        }
      triangulation.refine_global(g.global_refinements);
      if (g.distortion > 0)
        GridTools::distort_random(g.distortion, triangulation, true, 1234u);
    }

    template <int dim>
    void QuasistaticSolver<dim>::setup_system()
    {
      dof_handler.distribute_dofs(fe);
      owned = dof_handler.locally_owned_dofs();
      DoFTools::extract_locally_relevant_dofs(dof_handler, relevant);
      {
        std::vector<bool> u_components(fe.n_components(), false);
        std::fill(u_components.begin(), u_components.begin() + dim, true);
        displacement_dofs = DoFTools::extract_dofs(dof_handler, ComponentMask(u_components)) & owned;
      }

      // Boundary ids present anywhere in the mesh (collective), to check the prm against.
      std::set<types::boundary_id> local_ids;
      for (const auto &cell : triangulation.active_cell_iterators())
        if (cell->is_locally_owned())
          for (const auto &face : cell->face_iterators())
            if (face->at_boundary())
              local_ids.insert(face->boundary_id());
      std::vector<types::boundary_id> ids(local_ids.begin(), local_ids.end());
      ids = Utilities::MPI::compute_set_union(ids, comm);
      auto id_list = [&] {
        std::string s;
        for (auto i : ids)
          s += (s.empty() ? "" : ", ") + std::to_string(i);
        return s;
      };

      const auto constants = parse_function_constants(prm.boundary_conditions.constants);
      for (std::size_t k = 0; k < prm.boundary_conditions.conditions.size(); ++k)
        {
          const auto &c = prm.boundary_conditions.conditions[k];
          const std::string where = "Boundary conditions (boundary id " + std::to_string(c.boundary_id) + ")";
          if (c.type != "point displacement" && std::find(ids.begin(), ids.end(), c.boundary_id) == ids.end())
            throw InputError(where + ": the mesh has no boundary with this id (it has " + id_list() + ")");
          auto f = make_function<dim>(c.expressions, constants, where + "/function");
          if (c.type == "displacement" || c.type == "point displacement")
            {
              std::vector<bool> mask(fe.n_components(), false); // u's components; psi and lambda are free
              std::copy(c.components.begin(), c.components.end(), mask.begin());
              Dirichlet d{c.boundary_id, ComponentMask(mask), std::move(f), {}, c.type == "point displacement", {}, {}};
              if (d.at_point)
                {
                  double size = 0;
                  for (const auto &cell : triangulation.active_cell_iterators())
                    if (!cell->is_artificial())
                      size = std::max(size, cell->diameter());
                  for (unsigned int k = 0; k < dim; ++k)
                    d.point[k] = c.point[k];
                  std::set<std::pair<types::global_dof_index, unsigned int>> found;
                  for (const auto &cell : dof_handler.active_cell_iterators())
                    if (!cell->is_artificial())
                      for (const unsigned int v : cell->vertex_indices())
                        if (cell->vertex(v).distance(d.point) < 1e-8 * size)
                          for (unsigned int comp = 0; comp < dim; ++comp)
                            if (c.components[comp])
                              found.insert({cell->vertex_dof_index(v, comp), comp});
                  d.point_dofs.assign(found.begin(), found.end());
                  if (Utilities::MPI::max(static_cast<unsigned int>(found.size()), comm) == 0)
                    throw InputError(where + ": no mesh vertex at the point (" + Utilities::to_string(d.point[0]) + ", " +
                                     Utilities::to_string(d.point[1]) + (dim == 3 ? ", " + Utilities::to_string(d.point[dim - 1]) : "") +
                                     ")");
                }
              for (unsigned int comp = 0; comp < dim; ++comp)
                {
                  std::vector<bool> one(fe.n_components(), false);
                  one[comp] = true;
                  if (d.at_point)
                    {
                      IndexSet dofs(dof_handler.n_dofs());
                      for (const auto &[dof, dof_comp] : d.point_dofs)
                        if (dof_comp == comp && owned.is_element(dof))
                          dofs.add_index(dof);
                      d.component_dofs.push_back(dofs);
                    }
                  else
                    d.component_dofs.push_back(
                      DoFTools::extract_boundary_dofs(dof_handler, ComponentMask(one), {types::boundary_id(c.boundary_id)}) & owned);
                }
              dirichlet.push_back(std::move(d));
            }
          else
            {
              Neumann n{c.boundary_id, c.type == "pressure", std::move(f)};
              for (unsigned int comp = 0; comp < dim; ++comp)
                {
                  std::vector<bool> one(fe.n_components(), false);
                  one[comp] = true;
                  n.component_dofs.push_back(
                    DoFTools::extract_boundary_dofs(dof_handler, ComponentMask(one), {types::boundary_id(c.boundary_id)}) & owned);
                }
              neumann.push_back(std::move(n));
            }
        }
      if (!prm.verification.exact_displacement.empty())
        exact = make_function<dim>(prm.verification.exact_displacement, constants, "Verification/exact displacement");

      hanging.clear();
      hanging.reinit(relevant);
      DoFTools::make_hanging_node_constraints(dof_handler, hanging);
      for (const unsigned int direction : prm.geometry.periodic_directions) // u(upper) = u(lower)
        DoFTools::make_periodicity_constraints(dof_handler, 2 * direction, 2 * direction + 1, direction, hanging);
      hanging.close();
      constraints_hom.clear();
      constraints_hom.reinit(relevant);
      constraints_hom.merge(hanging);
      for (auto &d : dirichlet)
        for (const auto &[dof, value] : dirichlet_values(d, 0.0, true))
          if (relevant.is_element(dof) && !constraints_hom.is_constrained(dof))
            constraints_hom.add_line(dof);
      constraints_hom.close();

      TrilinosWrappers::SparsityPattern sp(owned, owned, relevant, comm);
      DoFTools::make_sparsity_pattern(dof_handler, sp, constraints_hom, false, Utilities::MPI::this_mpi_process(comm));
      sp.compress();
      system_matrix.reinit(sp);
      u_n.reinit(owned, comm);
      u.reinit(owned, comm);
      rhs.reinit(owned, comm);
      f_internal.reinit(owned, comm);
      f_reaction.reinit(owned, comm);
      ghosted.reinit(owned, relevant, comm);

      point_ids.clear();
      for (const auto &cell : dof_handler.active_cell_iterators())
        if (cell->is_locally_owned())
          {
            const auto key = cell_key<dim>(cell->id());
            for (unsigned int q = 0; q < quadrature.size(); ++q)
              point_ids.push_back({key, q});
          }
      requests.resize(point_ids.size());
      point_weights.assign(point_ids.size(), 0.0);
      for (std::size_t k = 0; k < point_ids.size(); ++k)
        requests[k].id = point_ids[k];
      cell_stress.assign(triangulation.n_active_cells(), {});
      cell_strain.assign(triangulation.n_active_cells(), {});
      material.set_kinematics(prm.discretization.finite_strain ? coupling::Kinematics::finite_strain
                                                               : coupling::Kinematics::small_strain);
      std::vector<std::array<double, 3>> positions;
      {
        FEValues<dim> fe_values(mapping, fe, quadrature, update_quadrature_points);
        for (const auto &cell : dof_handler.active_cell_iterators())
          if (cell->is_locally_owned())
            {
              fe_values.reinit(cell);
              for (unsigned int q = 0; q < quadrature.size(); ++q)
                {
                  std::array<double, 3> x{};
                  for (unsigned int d = 0; d < dim; ++d)
                    x[d] = fe_values.quadrature_point(q)[d];
                  positions.push_back(x);
                }
            }
      }
      std::string refused; // a parameter refused at some points (yield stress factor) ends every rank
      try
        {
          material.set_point_positions(positions);
          material.setup(point_ids);
        }
      catch (const InputError &e)
        {
          refused = e.what();
        }
      for (const auto &r : Utilities::MPI::all_gather(comm, refused))
        if (!r.empty())
          throw InputError(r);
    }

    template <int dim>
    std::map<types::global_dof_index, double> QuasistaticSolver<dim>::dirichlet_values(Dirichlet &d, double time, bool zero)
    {
      std::map<types::global_dof_index, double> values;
      d.function->set_time(time);
      if (!d.at_point)
        {
          if (zero)
            VectorTools::interpolate_boundary_values(mapping, dof_handler, d.id,
                                                     Functions::ZeroFunction<dim>(fe.n_components()), values, d.mask);
          else if (fe.n_components() > dim)
            VectorTools::interpolate_boundary_values(mapping, dof_handler, d.id,
                                                     DisplacementPart<dim>(*d.function, fe.n_components()), values, d.mask);
          else
            VectorTools::interpolate_boundary_values(mapping, dof_handler, d.id, *d.function, values, d.mask);
          return values;
        }
      Vector<double> g(dim);
      d.function->vector_value(d.point, g);
      for (const auto &[dof, comp] : d.point_dofs)
        values[dof] = zero ? 0.0 : g(comp);
      return values;
    }

    template <int dim>
    void QuasistaticSolver<dim>::make_step_constraints(double time)
    {
      // Newton predictor of a step (step-44): the increment of the Dirichlet data, g(t_new) - u_n, as
      // inhomogeneous constraints; later corrections use constraints_hom.
      ghosted = u_n;
      constraints_step.clear();
      constraints_step.reinit(relevant);
      constraints_step.merge(hanging);
      for (auto &d : dirichlet)
        {
          for (const auto &[dof, value] : dirichlet_values(d, time, false))
            if (relevant.is_element(dof) && !constraints_step.is_constrained(dof))
              {
                constraints_step.add_line(dof);
                constraints_step.set_inhomogeneity(dof, value - ghosted(dof));
              }
        }
      constraints_step.close();
    }

    /// Replaces the volumetric part of one tensor per quadrature point by its cell average (B-bar).
  } // namespace internal
} // namespace fe2dem::macro
