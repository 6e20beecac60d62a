// The quasistatic solver's class and helpers. Its members are defined by phase in solver_setup,
// solver_assembly, solver_newton, solver_output, solver_checkpoint and solver_run.impl.h; the last,
// included by quasistatic_solver_2d.cc and _3d.cc (one instantiation each, so the two slow deal.II
// translation units build in parallel), brings in the others.
#pragma once

#include <fe2dem/coupling/checkpoint.h>
#include <fe2dem/coupling/finite_strain.h>
#include <fe2dem/micro/rve.h>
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
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <memory>
#include <numeric>
#include <optional>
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

    template <int dim>
    SymmetricTensor<2, dim> to_symmetric(const coupling::Tensor2<dim> &t)
    {
      SymmetricTensor<2, dim> s;
      for (unsigned int i = 0; i < dim; ++i)
        for (unsigned int j = i; j < dim; ++j)
          s[i][j] = 0.5 * (t[coupling::index2<dim>(i, j)] + t[coupling::index2<dim>(j, i)]);
      return s;
    }

    /// The macro side of the coupling boundary (coupling/tensor.h): a strain as the materials take it.
    template <int dim>
    coupling::Tensor2<dim> to_tensor2(const SymmetricTensor<2, dim> &s)
    {
      coupling::Tensor2<dim> t;
      for (unsigned int i = 0; i < dim; ++i)
        for (unsigned int j = 0; j < dim; ++j)
          t[coupling::index2<dim>(i, j)] = s[i][j];
      return t;
    }
    /// ... and a displacement gradient (finite strain).
    template <int dim>
    coupling::Tensor2<dim> to_tensor2(const Tensor<2, dim> &g)
    {
      coupling::Tensor2<dim> t;
      for (unsigned int i = 0; i < dim; ++i)
        for (unsigned int j = 0; j < dim; ++j)
          t[coupling::index2<dim>(i, j)] = g[i][j];
      return t;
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

    /// The finite element: FE_Q(degree)^dim for u; with the second-gradient model (D > 0) also the
    /// relaxed gradient psi and the Lagrange multiplier lambda of psi = Grad u, both FE_Q(degree - 1)^(dim^2)
    /// (Q2-Q1-Q1 for degree 2). Components: u 0..dim-1, psi_ij dim + i dim + j, lambda_ij after.
    /// With lambda in psi's space the psi-lambda block is that space's mass matrix, so the constraint makes
    /// psi the L2 projection of Grad u and the saddle point is regular on any mesh (the inf-sup condition
    /// of the multiplier holds through psi alone). The Q0 multiplier of Matsushima, Chambon & Caillerie
    /// (IJNME 54 (2002) 499) is not: u's edge dofs see only the normal-derivative components, so
    /// lambda_iy alternating in x (lambda_ix in y) is held by psi at the boundary only; a layer periodic in
    /// x with an even number of columns is singular with it (found on the 4 x 80 shear layer).
    template <int dim>
    std::unique_ptr<FESystem<dim>> make_element(const Parameters &p)
    {
      const auto &d = p.discretization;
      if (d.second_gradient_modulus <= 0)
        return std::make_unique<FESystem<dim>>(FE_Q<dim>(d.degree), dim);
      if (d.degree < 2 || d.finite_strain || p.linear_solver.type != "direct" || !(d.second_gradient_penalty > 0))
        throw InputError("Finite element/second gradient modulus > 0 needs degree >= 2, small strain, second gradient "
                         "penalty > 0 and Linear solver/type = direct");
      return std::make_unique<FESystem<dim>>(FE_Q<dim>(d.degree), dim, FE_Q<dim>(d.degree - 1), 2 * dim * dim);
    }

    /// A function of the displacement's dim components seen as one of all n components of the element
    /// (the others 0): Dirichlet data and the exact field of the second-gradient element.
    template <int dim>
    class DisplacementPart : public Function<dim>
    {
    public:
      DisplacementPart(const Function<dim> &u, unsigned int n_components) : Function<dim>(n_components), u_(u) {}
      double value(const Point<dim> &x, unsigned int c) const override { return c < dim ? u_.value(x, c) : 0.0; }
      void   vector_value(const Point<dim> &x, Vector<double> &values) const override
      {
        Vector<double> v(dim);
        u_.vector_value(x, v);
        values = 0;
        for (unsigned int c = 0; c < dim; ++c)
          values(c) = v(c);
      }

    private:
      const Function<dim> &u_;
    };

    template <int dim>
    class QuasistaticSolver
    {
    public:
      QuasistaticSolver(const Parameters &p, coupling::MaterialEvaluator<dim> &material, MPI_Comm comm);
      RunSummary run(const Restart &restart);
      /// --check: the set-up of a run (mesh, boundary ids, functions, material points), and every
      /// function evaluated at the start and the end time; throws InputError for what a run refuses.
      void       check();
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
      /// Finite strain, one cell: the reference gradients G[i][q] = Grad N_i(X_q) and the derivatives
      /// G_bar[i][q] of the points' deformation gradient by the dof i (G, or those of F-bar with the
      /// mean dilatation), and what the second derivatives of F-bar need.
      struct FiniteStrainCell
      {
        bool                                     mean   = false;
        double                                   J_mean = 1;
        std::vector<Tensor<2, dim>>              F;
        std::vector<double>                      alpha;
        std::vector<std::vector<Tensor<2, dim>>> G, G_bar, M; ///< M = F^-1 G (mean dilatation)
        std::vector<std::vector<double>>         a;
        FullMatrix<double>                       Z;
        /// P : d2 F_bar_q / du_i du_j (0 without the mean dilatation)
        double second_derivative(unsigned int i, unsigned int j, unsigned int q, const coupling::Tensor2<dim> &P) const;
      };
      void     gradient_operators(const FEValues<dim> &fe_values, FiniteStrainCell &cell) const;
      /// What the material points of a cell get from `ghosted`: the strains (below), or H = Grad u.
      void     point_inputs(const FEValues<dim> &fe_values, std::vector<coupling::Tensor2<dim>> &inputs) const;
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
      struct Neumann;
      /// The internal force on the displacement dofs of a loaded boundary: the force that the body carries
      /// across it, equal to the applied load at equilibrium (history.csv: edge_force_ID_AXIS).
      std::vector<double> edge_force_of(const Neumann &boundary);
      /// The norm of v - the exact displacement at `time` (Verification/exact displacement).
      double distance_to_exact(const LA &v, double time, VectorTools::NormType norm);

      const Parameters                 &prm;
      coupling::MaterialEvaluator<dim> &material;
      MPI_Comm                          comm;
      ConditionalOStream                pcout;
      TimerOutput                       timer;

      parallel::distributed::Triangulation<dim> triangulation;
      std::unique_ptr<FESystem<dim>>            element;
      const FESystem<dim>                      &fe;
      const double                              second_gradient; ///< D, 0: first gradient only
      MappingQ<dim>                             mapping;
      QGauss<dim>                               quadrature;
      QGauss<dim - 1>                           face_quadrature;
      DoFHandler<dim>                           dof_handler;
      IndexSet                                  owned, relevant;
      IndexSet                                  displacement_dofs; ///< owned dofs of u (all, without psi and lambda)
      AffineConstraints<double>                 hanging, constraints_hom, constraints_step; ///< hanging: of the mesh (hanging nodes, periodicity)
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
        std::vector<IndexSet>                component_dofs{}; ///< owned displacement dofs of the boundary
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

  } // namespace internal
} // namespace fe2dem::macro
