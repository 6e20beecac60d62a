// The quasistatic solver, included by quasistatic_solver_2d.cc and _3d.cc (one instantiation each, so
// the two slow deal.II translation units build in parallel).
#pragma once

#include <fe2dem/coupling/checkpoint.h>
#include <fe2dem/macro/quasistatic_solver.h>
#include <fe2dem/base/files.h>
#include <fe2dem/base/errors.h>

#include <deal.II/base/conditional_ostream.h>
#include <deal.II/base/function_parser.h>
#include <deal.II/base/index_set.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/base/symmetric_tensor.h>
#include <deal.II/base/timer.h>
#include <deal.II/base/utilities.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_q.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/grid_in.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/solver_cg.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/trilinos_precondition.h>
#include <deal.II/lac/trilinos_solver.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_sparsity_pattern.h>
#include <deal.II/lac/trilinos_vector.h>
#include <deal.II/numerics/data_out.h>
#include <deal.II/numerics/vector_tools.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <memory>
#include <numeric>
#include <sstream>
#include <unordered_map>

namespace fe2dem::macro
{
  namespace internal
  {
    using namespace dealii;
    using base::InputError;
    using coupling::CheckpointData;
    using coupling::MaterialPointId;
    using coupling::MaterialRequest;
    using coupling::MaterialResponse;
    using coupling::MaterialStatus;
    using LA = TrilinosWrappers::MPI::Vector;

    /// Partition-independent key of a cell: its level in the top byte, then the coarse cell and the
    /// child indices of its refinement path in base 2^dim.
    template <int dim>
    std::uint64_t cell_key(const CellId &id)
    {
      const auto    children = id.get_child_indices();
      std::uint64_t code     = id.get_coarse_cell_id();
      for (const auto c : children)
        {
          if (code >= (std::uint64_t(1) << (56 - dim)))
            throw InputError("the mesh is too fine for 64-bit material-point ids (coarse cells x refinements)");
          code = code * (1u << dim) + c;
        }
      return (std::uint64_t(children.size()) << 56) | code;
    }

    inline std::map<std::string, double> parse_constants(const std::string &text)
    {
      std::map<std::string, double> c{{"pi", numbers::PI}};
      for (const auto &item : Utilities::split_string_list(text, ','))
        {
          const auto eq = item.find('=');
          if (eq == std::string::npos)
            throw InputError("Boundary conditions/function constants: '" + item + "' is not 'name=value'");
          const std::string name = Utilities::trim(item.substr(0, eq));
          try
            {
              c[name] = Utilities::string_to_double(Utilities::trim(item.substr(eq + 1)));
            }
          catch (...)
            {
              throw InputError("Boundary conditions/function constants: the value of '" + name + "' is not a number");
            }
        }
      return c;
    }

    template <int dim>
    std::unique_ptr<FunctionParser<dim>> make_function(const std::vector<std::string> &expressions,
                                                       const std::map<std::string, double> &constants,
                                                       const std::string &parameter)
    {
      auto f = std::make_unique<FunctionParser<dim>>(expressions.size());
      try
        {
          f->initialize(dim == 2 ? "x,y,t" : "x,y,z,t", expressions, constants, true);
          // Parse errors of muparser show up at the first evaluation: evaluate once here.
          Vector<double> v(expressions.size());
          f->vector_value(Point<dim>(), v);
        }
      catch (const ExceptionBase &e)
        {
          std::ostringstream s;
          e.print_info(s);
          std::string msg = s.str();
          while (!msg.empty() && std::isspace(static_cast<unsigned char>(msg.back())))
            msg.pop_back();
          throw InputError(parameter + ": cannot evaluate '" + std::accumulate(std::next(expressions.begin()), expressions.end(), expressions.front(), [](const std::string &a, const std::string &b) { return a + "; " + b; }) + "': " + msg);
        }
      return f;
    }

    template <int dim>
    SymmetricTensor<2, dim> to_symmetric(const coupling::Tensor2<dim> &t)
    {
      SymmetricTensor<2, dim> s;
      for (unsigned int i = 0; i < dim; ++i)
        for (unsigned int j = i; j < dim; ++j)
          s[i][j] = 0.5 * (t[coupling::index2<dim>(i, j)] + t[coupling::index2<dim>(j, i)]);
      return s;
    }

    template <int dim>
    SymmetricTensor<4, dim> to_symmetric(const coupling::Tensor4<dim> &t)
    {
      SymmetricTensor<4, dim> s;
      for (unsigned int i = 0; i < dim; ++i)
        for (unsigned int j = i; j < dim; ++j)
          for (unsigned int k = 0; k < dim; ++k)
            for (unsigned int l = k; l < dim; ++l)
              s[i][j][k][l] = t[coupling::index4<dim>(i, j, k, l)];
      return s;
    }

    /// Component names of a symmetric tensor for the output: xx, yy, (zz,) xy, (xz, yz).
    template <int dim>
    std::vector<std::pair<unsigned int, unsigned int>> symmetric_components()
    {
      if (dim == 2)
        return {{0, 0}, {1, 1}, {0, 1}};
      return {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
    }

    inline std::string axis_name(unsigned int d) { return std::string(1, "xyz"[d]); }

    template <int dim>
    class QuasistaticSolver
    {
    public:
      QuasistaticSolver(const Parameters &p, coupling::MaterialEvaluator<dim> &material, MPI_Comm comm);
      RunSummary run(const Restart &restart);
      void       silence_timer() { timer.disable_output(); }

    private:
      struct Assembly
      {
        bool        failed = false;
        std::string failure;
        unsigned    n_not_converged = 0;
        std::string first_not_converged; ///< "cell c, q k" of one of them, for the log
        double      residual_norm   = 0;
      };

      void     make_grid();
      void     setup_system();
      void     make_step_constraints(double time);
      /// The residual f_ext(time) - f_int(u) and, with_matrix, the tangent. For the predictor
      /// (load_increment_from >= 0) the right-hand side is the load increment f_ext(time) -
      /// f_ext(load_increment_from) only; the inhomogeneous constraints add the Dirichlet increment.
      Assembly assemble(const LA &u_owned, const AffineConstraints<double> &constraints, bool with_matrix, double time,
                        double load_increment_from = -1);
      void     solve_linear(LA &du);
      /// The strain operators B[i][q] = sym grad N_i(x_q) of a cell. With `volumetric strain = cell
      /// mean` their volumetric part is the cell's mean one (B-bar: Hughes 1980, IJNME 15:1413; Hughes,
      /// The Finite Element Method, 2000, Sec. 4.5.2): B_i + (mean div N_i - div N_i(x_q)) / dim 1.
      void     strain_operators(const FEValues<dim> &fe_values, std::vector<std::vector<SymmetricTensor<2, dim>>> &B) const;
      /// The material points' strains of a cell from `ghosted`, with the same volumetric part as B.
      void     point_strains(const FEValues<dim> &fe_values, std::vector<SymmetricTensor<2, dim>> &strains) const;
      /// The largest strain norm that du makes at a material point, and that point ("cell c, q k").
      std::pair<double, std::string> largest_strain_of(const LA &du);
      bool     newton_step(double t_old, double t_new, StepRecord &record, std::string &failure);
      void     record_step(const StepRecord &record, double wall);
      void     write_history_files();
      void     write_fields(unsigned int step, double time);
      void     write_pvd();
      std::string write_checkpoint_file(unsigned int step, double time, double step_size);
      void     restore(const Restart &restart, unsigned int &step, double &time, double &step_size);
      void     finish(RunSummary &summary);
      std::vector<double> reactions_of(int boundary_id);

      const Parameters                 &prm;
      coupling::MaterialEvaluator<dim> &material;
      MPI_Comm                          comm;
      ConditionalOStream                pcout;
      TimerOutput                       timer;

      parallel::distributed::Triangulation<dim> triangulation;
      FESystem<dim>                             fe;
      MappingQ<dim>                             mapping;
      QGauss<dim>                               quadrature;
      QGauss<dim - 1>                           face_quadrature;
      DoFHandler<dim>                           dof_handler;
      IndexSet                                  owned, relevant;
      AffineConstraints<double>                 hanging, constraints_hom, constraints_step;
      TrilinosWrappers::SparseMatrix            system_matrix;
      LA                                        u_n, u, rhs, f_internal, f_reaction; ///< f_reaction = f_int - f_ext, all dofs
      LA                                        ghosted;

      struct Dirichlet
      {
        int                                  id;
        ComponentMask                        mask;
        std::unique_ptr<FunctionParser<dim>> function;
        std::vector<IndexSet>                component_dofs; ///< owned boundary dofs per component
        bool                                 at_point = false; ///< a mesh vertex, not a boundary
        Point<dim>                           point;
        std::vector<std::pair<types::global_dof_index, unsigned int>> point_dofs; ///< (dof, component), relevant
      };
      /// The prescribed values of one Dirichlet condition on the relevant dofs (zero: homogeneous).
      std::map<types::global_dof_index, double> dirichlet_values(Dirichlet &d, double time, bool zero);
      struct Neumann
      {
        int                                  id;
        bool                                 pressure;
        std::unique_ptr<FunctionParser<dim>> function;
      };
      std::vector<Dirichlet>               dirichlet;
      std::vector<Neumann>                 neumann;
      std::unique_ptr<FunctionParser<dim>> exact;

      std::vector<MaterialPointId>       point_ids;
      std::vector<MaterialRequest<dim>>  requests;
      std::vector<MaterialResponse<dim>> responses;
      std::vector<std::array<double, dim * dim>> cell_stress, cell_strain; ///< by active cell index
      std::vector<double>                point_weights; ///< JxW of every material point, in point_ids order
      std::array<double, dim * dim>      average_stress{}, average_strain{}, min_stress{}, max_stress{};

      std::vector<std::string>                 history_rows, newton_rows;
      std::vector<std::pair<std::string, double>> last_statistics; ///< of the material, last step
      std::string                              history_header;
      std::vector<std::pair<double, std::string>> pvd_records;
      std::vector<std::string>                 checkpoints_written;
      std::chrono::steady_clock::time_point    start = std::chrono::steady_clock::now();
      double                                   wall_before_restart = 0;
      double                                   wall() const
      {
        return wall_before_restart + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      }
    };

    template <int dim>
    QuasistaticSolver<dim>::QuasistaticSolver(const Parameters &p, coupling::MaterialEvaluator<dim> &m, MPI_Comm c)
      : prm(p)
      , material(m)
      , comm(c)
      , pcout(std::cout, Utilities::MPI::this_mpi_process(c) == 0)
      , timer(c, pcout, TimerOutput::summary, TimerOutput::wall_times)
      , triangulation(c)
      , fe(FE_Q<dim>(p.discretization.degree), dim)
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

      const auto constants = parse_constants(prm.boundary_conditions.constants);
      for (std::size_t k = 0; k < prm.boundary_conditions.conditions.size(); ++k)
        {
          const auto &c = prm.boundary_conditions.conditions[k];
          const std::string where = "Boundary conditions (boundary id " + std::to_string(c.boundary_id) + ")";
          if (c.type != "point displacement" && std::find(ids.begin(), ids.end(), c.boundary_id) == ids.end())
            throw InputError(where + ": the mesh has no boundary with this id (it has " + id_list() + ")");
          auto f = make_function<dim>(c.expressions, constants, where + "/function");
          if (c.type == "displacement" || c.type == "point displacement")
            {
              Dirichlet d{c.boundary_id, ComponentMask(c.components), std::move(f), {}, c.type == "point displacement", {}, {}};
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
                  std::vector<bool> one(dim, false);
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
            neumann.push_back({c.boundary_id, c.type == "pressure", std::move(f)});
        }
      if (!prm.verification.exact_displacement.empty())
        exact = make_function<dim>(prm.verification.exact_displacement, constants, "Verification/exact displacement");

      hanging.clear();
      hanging.reinit(relevant);
      DoFTools::make_hanging_node_constraints(dof_handler, hanging);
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
      material.setup(point_ids);
    }

    template <int dim>
    std::map<types::global_dof_index, double> QuasistaticSolver<dim>::dirichlet_values(Dirichlet &d, double time, bool zero)
    {
      std::map<types::global_dof_index, double> values;
      d.function->set_time(time);
      if (!d.at_point)
        {
          if (zero)
            VectorTools::interpolate_boundary_values(mapping, dof_handler, d.id, Functions::ZeroFunction<dim>(dim), values, d.mask);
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
    template <int dim>
    void to_cell_mean_dilatation(const FEValues<dim> &fe_values, std::vector<SymmetricTensor<2, dim>> &by_q)
    {
      double cell_volume = 0, mean = 0;
      for (unsigned int q = 0; q < by_q.size(); ++q)
        {
          cell_volume += fe_values.JxW(q);
          mean += trace(by_q[q]) * fe_values.JxW(q);
        }
      mean /= cell_volume;
      for (auto &t : by_q)
        t += ((mean - trace(t)) / dim) * unit_symmetric_tensor<dim>();
    }

    template <int dim>
    void QuasistaticSolver<dim>::strain_operators(const FEValues<dim>                                &fe_values,
                                                  std::vector<std::vector<SymmetricTensor<2, dim>>> &B) const
    {
      const FEValuesExtractors::Vector displacement(0);
      const unsigned int               n_q = fe_values.n_quadrature_points, n_dofs = fe_values.dofs_per_cell;
      B.resize(n_dofs);
      for (unsigned int i = 0; i < n_dofs; ++i)
        {
          B[i].resize(n_q);
          for (unsigned int q = 0; q < n_q; ++q)
            B[i][q] = fe_values[displacement].symmetric_gradient(i, q);
          if (prm.discretization.mean_dilatation)
            to_cell_mean_dilatation(fe_values, B[i]);
        }
    }

    template <int dim>
    void QuasistaticSolver<dim>::point_strains(const FEValues<dim>                  &fe_values,
                                               std::vector<SymmetricTensor<2, dim>> &strains) const
    {
      const FEValuesExtractors::Vector displacement(0);
      fe_values[displacement].get_function_symmetric_gradients(ghosted, strains);
      if (prm.discretization.mean_dilatation)
        to_cell_mean_dilatation(fe_values, strains);
    }

    template <int dim>
    typename QuasistaticSolver<dim>::Assembly
    QuasistaticSolver<dim>::assemble(const LA &u_owned, const AffineConstraints<double> &constraints, bool with_matrix,
                                     double time, double load_increment_from)
    {
      Assembly result;
      ghosted = u_owned;
      const FEValuesExtractors::Vector displacement(0);
      FEValues<dim>     fe_values(mapping, fe, quadrature, update_gradients | update_JxW_values);
      FEFaceValues<dim> fe_face(mapping, fe, face_quadrature,
                                update_values | update_quadrature_points | update_normal_vectors | update_JxW_values);
      const unsigned int n_q = quadrature.size(), dofs_per_cell = fe.n_dofs_per_cell();
      std::vector<SymmetricTensor<2, dim>> strains(n_q);

      {
        TimerOutput::Scope scope(timer, "material evaluate");
        std::size_t        k = 0;
        for (const auto &cell : dof_handler.active_cell_iterators())
          if (cell->is_locally_owned())
            {
              fe_values.reinit(cell);
              point_strains(fe_values, strains);
              for (unsigned int q = 0; q < n_q; ++q, ++k)
                for (unsigned int i = 0; i < dim; ++i)
                  for (unsigned int j = 0; j < dim; ++j)
                    requests[k].strain[coupling::index2<dim>(i, j)] = strains[q][i][j];
            }
        material.evaluate(requests, with_matrix, responses);
      }

      // A failed material point (or a non-finite stress) ends the attempt on every rank.
      std::string local_failure;
      for (std::size_t k = 0; k < responses.size(); ++k)
        {
          bool finite = true;
          for (double s : responses[k].stress)
            finite = finite && std::isfinite(s);
          if (responses[k].status == MaterialStatus::failed || !finite)
            {
              if (local_failure.empty())
                local_failure = "material point (" + coupling::point_name(point_ids[k]) + "): " +
                                (finite ? responses[k].message : std::string("non-finite stress"));
            }
          else if (responses[k].status == MaterialStatus::not_converged)
            {
              if (result.n_not_converged++ == 0)
                result.first_not_converged = coupling::point_name(point_ids[k]);
            }
        }
      result.n_not_converged = Utilities::MPI::sum(result.n_not_converged, comm);
      if (result.n_not_converged > 0) // the lowest rank's first one, the same on every rank
        for (const auto &first : Utilities::MPI::all_gather(comm, result.first_not_converged))
          if (!first.empty())
            {
              result.first_not_converged = first;
              break;
            }
      const auto failures = Utilities::MPI::all_gather(comm, local_failure);
      for (const auto &f : failures)
        if (!f.empty())
          {
            result.failed  = true;
            result.failure = f;
            return result;
          }

      TimerOutput::Scope scope(timer, "assemble");
      if (with_matrix)
        system_matrix = 0;
      rhs        = 0;
      f_internal = 0;
      f_reaction = 0;
      FullMatrix<double>                   cell_matrix(dofs_per_cell, dofs_per_cell);
      Vector<double>                       cell_rhs(dofs_per_cell), cell_internal(dofs_per_cell);
      std::vector<types::global_dof_index> dofs(dofs_per_cell);
      std::vector<std::vector<SymmetricTensor<2, dim>>> B;
      std::vector<SymmetricTensor<2, dim>>              c_grad(dofs_per_cell);
      for (auto &f : neumann)
        f.function->set_time(time);
      std::array<double, dim * dim> stress_sum{}, strain_sum{};
      double                        volume = 0;
      min_stress.fill(std::numeric_limits<double>::max());
      max_stress.fill(-std::numeric_limits<double>::max());
      std::size_t k = 0;
      for (const auto &cell : dof_handler.active_cell_iterators())
        if (cell->is_locally_owned())
          {
            fe_values.reinit(cell);
            cell->get_dof_indices(dofs);
            cell_matrix   = 0;
            cell_internal = 0;
            cell_rhs      = 0;
            strain_operators(fe_values, B);
            std::array<double, dim * dim> cs{}, ce{};
            double                        cell_volume = 0;
            for (unsigned int q = 0; q < n_q; ++q, ++k)
              {
                const double                  jxw   = fe_values.JxW(q);
                point_weights[k]                    = jxw;
                const SymmetricTensor<2, dim> sigma = to_symmetric<dim>(responses[k].stress);
                // Internal force f_i = int B_i : sigma, tangent K_ij = int B_i : C : B_j (step-18).
                for (unsigned int i = 0; i < dofs_per_cell; ++i)
                  cell_internal(i) += (B[i][q] * sigma) * jxw;
                if (with_matrix)
                  {
                    const SymmetricTensor<4, dim> C = to_symmetric<dim>(responses[k].tangent);
                    for (unsigned int j = 0; j < dofs_per_cell; ++j)
                      c_grad[j] = C * B[j][q];
                    for (unsigned int i = 0; i < dofs_per_cell; ++i)
                      for (unsigned int j = 0; j < dofs_per_cell; ++j)
                        cell_matrix(i, j) += (B[i][q] * c_grad[j]) * jxw;
                  }
                for (unsigned int ij = 0; ij < dim * dim; ++ij)
                  {
                    cs[ij] += responses[k].stress[ij] * jxw;
                    ce[ij] += requests[k].strain[ij] * jxw;
                    min_stress[ij] = std::min(min_stress[ij], responses[k].stress[ij]);
                    max_stress[ij] = std::max(max_stress[ij], responses[k].stress[ij]);
                  }
                cell_volume += jxw;
              }
            for (unsigned int ij = 0; ij < dim * dim; ++ij)
              {
                stress_sum[ij] += cs[ij];
                strain_sum[ij] += ce[ij];
                cell_stress[cell->active_cell_index()][ij] = cs[ij] / cell_volume;
                cell_strain[cell->active_cell_index()][ij] = ce[ij] / cell_volume;
              }
            volume += cell_volume;

            for (const auto &face : cell->face_iterators())
              if (face->at_boundary())
                for (const auto &n : neumann)
                  if (static_cast<int>(face->boundary_id()) == n.id)
                    {
                      fe_face.reinit(cell, face);
                      Vector<double> value(n.pressure ? 1 : dim);
                      auto traction_at = [&](unsigned int q, double t) {
                        n.function->set_time(t);
                        n.function->vector_value(fe_face.quadrature_point(q), value);
                        Tensor<1, dim> traction;
                        for (unsigned int d = 0; d < dim; ++d)
                          traction[d] = n.pressure ? -value(0) * fe_face.normal_vector(q)[d] : value(d);
                        return traction;
                      };
                      for (unsigned int q = 0; q < face_quadrature.size(); ++q)
                        {
                          Tensor<1, dim> traction = traction_at(q, time);
                          if (load_increment_from >= 0)
                            traction -= traction_at(q, load_increment_from);
                          for (unsigned int i = 0; i < dofs_per_cell; ++i)
                            cell_rhs(i) += fe_face[displacement].value(i, q) * traction * fe_face.JxW(q);
                        }
                    }
            if (load_increment_from < 0)
              cell_rhs -= cell_internal;
            if (with_matrix)
              constraints.distribute_local_to_global(cell_matrix, cell_rhs, dofs, system_matrix, rhs);
            else
              constraints.distribute_local_to_global(cell_rhs, dofs, rhs);
            f_internal.add(dofs, cell_internal);
            cell_rhs *= -1.0;
            if (load_increment_from < 0) // a predictor's reactions are those of the next assembly
              f_reaction.add(dofs, cell_rhs);
          }
      if (with_matrix)
        system_matrix.compress(VectorOperation::add);
      rhs.compress(VectorOperation::add);
      f_internal.compress(VectorOperation::add);
      f_reaction.compress(VectorOperation::add);

      volume = Utilities::MPI::sum(volume, comm);
      for (unsigned int ij = 0; ij < dim * dim; ++ij)
        {
          average_stress[ij] = Utilities::MPI::sum(stress_sum[ij], comm) / volume;
          average_strain[ij] = Utilities::MPI::sum(strain_sum[ij], comm) / volume;
          min_stress[ij]     = Utilities::MPI::min(min_stress[ij], comm);
          max_stress[ij]     = Utilities::MPI::max(max_stress[ij], comm);
        }
      result.residual_norm = rhs.l2_norm();
      return result;
    }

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
    void QuasistaticSolver<dim>::record_step(const StepRecord &record, double wall_time)
    {
      std::vector<int> ids;
      for (const auto &d : dirichlet)
        if (std::find(ids.begin(), ids.end(), d.id) == ids.end())
          ids.push_back(d.id);
      std::ostringstream row, header;
      header << "step,time,load_factor,newton_iterations,residual,cutbacks";
      row << std::setprecision(12) << record.step << ',' << record.time << ',' << record.time / prm.time.end_time << ','
          << record.iterations << ',' << (record.residuals.empty() ? 0.0 : record.residuals.back()) << ',' << record.cutbacks;
      for (int id : ids)
        {
          const auto r = reactions_of(id);
          for (unsigned int c = 0; c < dim; ++c)
            {
              header << ",reaction_" << id << '_' << axis_name(c);
              row << ',' << r[c];
            }
        }
      for (const auto &[i, j] : symmetric_components<dim>())
        {
          header << ",stress_" << axis_name(i) << axis_name(j);
          row << ',' << average_stress[coupling::index2<dim>(i, j)];
        }
      for (const auto &[i, j] : symmetric_components<dim>())
        {
          header << ",strain_" << axis_name(i) << axis_name(j);
          row << ',' << average_strain[coupling::index2<dim>(i, j)];
        }
      if (exact)
        {
          ghosted = u;
          exact->set_time(record.time);
          Vector<float> cell_errors(triangulation.n_active_cells());
          const QGauss<dim> q(fe.degree + 2);
          VectorTools::integrate_difference(mapping, dof_handler, ghosted, *exact, cell_errors, q, VectorTools::L2_norm);
          const double l2 = VectorTools::compute_global_error(triangulation, cell_errors, VectorTools::L2_norm);
          VectorTools::integrate_difference(mapping, dof_handler, ghosted, *exact, cell_errors, q, VectorTools::H1_seminorm);
          const double h1 = VectorTools::compute_global_error(triangulation, cell_errors, VectorTools::H1_seminorm);
          header << ",error_l2,error_h1";
          row << ',' << l2 << ',' << h1;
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
            row << ',' << (sums.back() > 0 ? sums[f] / sums.back() : 0.0);
          }
      }
      last_statistics = material.step_statistics();
      for (const auto &[name, value] : last_statistics)
        {
          header << ',' << name;
          row << ',' << value;
        }
      header << ",wall_time";
      row << ',' << wall_time;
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
      d.material             = material.name();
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

    template <int dim>
    void QuasistaticSolver<dim>::write_fields(unsigned int step, double time)
    {
      TimerOutput::Scope scope(timer, "output");
      ghosted = u;
      DataOut<dim> data_out;
      data_out.attach_dof_handler(dof_handler);
      const std::vector<std::string> names(dim, "displacement");
      const std::vector<DataComponentInterpretation::DataComponentInterpretation> interpretation(
        dim, DataComponentInterpretation::component_is_part_of_vector);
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
          ghosted = u;
          exact->set_time(summary.final_time);
          Vector<float>     cell_errors(triangulation.n_active_cells());
          const QGauss<dim> q(fe.degree + 2);
          VectorTools::integrate_difference(mapping, dof_handler, ghosted, *exact, cell_errors, q, VectorTools::L2_norm);
          summary.error_l2 = VectorTools::compute_global_error(triangulation, cell_errors, VectorTools::L2_norm);
          VectorTools::integrate_difference(mapping, dof_handler, ghosted, *exact, cell_errors, q, VectorTools::H1_seminorm);
          summary.error_h1 = VectorTools::compute_global_error(triangulation, cell_errors, VectorTools::H1_seminorm);
          LA zero(owned, comm);
          ghosted = zero;
          VectorTools::integrate_difference(mapping, dof_handler, ghosted, *exact, cell_errors, q, VectorTools::L2_norm);
          summary.exact_l2_norm = VectorTools::compute_global_error(triangulation, cell_errors, VectorTools::L2_norm);
        }
    }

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

      while (t < tp.end_time * (1 - 1e-12))
        {
          StepRecord record;
          record.step = step + 1;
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
