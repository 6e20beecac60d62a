// Parameters of a quasistatic macroscale run, one struct per prm section (the shape of deal.II's
// step-44): static declare, parse, and checks that name the parameter. No FE header here.
#pragma once

#include <fe2dem/coupling/material_parameters.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace dealii
{
  class ParameterHandler;
  template <int dim>
  class FunctionParser;
}

namespace fe2dem::macro
{
  struct GeometryParameters
  {
    std::string         type = "box"; ///< box | plate with hole | gmsh
    std::vector<double> lower_corner, upper_corner;
    std::vector<unsigned int> subdivisions;
    double              hole_radius = 0.5, plate_half_width = 1.0, plate_padding = 1.0, thickness = 1.0;
    std::string         mesh_file;
    unsigned int        global_refinements = 0;
    double              distortion         = 0.0;
    std::vector<unsigned int> periodic_directions; ///< box: 0 = x (ids 0/1), 1 = y (2/3), 2 = z (4/5)

    static void declare(dealii::ParameterHandler &prm);
    void        parse(dealii::ParameterHandler &prm, int dim);
  };

  struct DiscretizationParameters
  {
    unsigned int degree = 1, quadrature_points = 0; ///< 0: degree + 1 Gauss points per direction
    /// Every Gauss point of a cell takes the cell's mean volumetric strain (B-bar), not its own.
    bool mean_dilatation = false;
    /// Total Lagrangian (finite strain): the materials get H = Grad u and answer P (coupling/material.h).
    bool finite_strain = false;
    /// D of the local second-gradient model (Chambon, Caillerie & Matsushima 2001): the double stress
    /// Sigma_ijk = D psi_ij,k of a relaxed gradient psi tied to Grad u by a Lagrange multiplier. 0: the
    /// first-gradient model (the default, bitwise today's).
    double second_gradient_modulus = 0;
    /// beta of the added energy beta/2 |Grad u - psi|^2 (an augmented Lagrangian): 0 where psi = Grad u
    /// holds, it stiffens the modes within elements that the multiplier does not see.
    double second_gradient_penalty = 0;

    static void declare(dealii::ParameterHandler &prm);
    void        parse(dealii::ParameterHandler &prm);
  };

  /// One boundary condition on one boundary id: prescribed displacement components, a traction
  /// vector, or a pressure (positive pushing into the body); expressions of x, y, (z,) t.
  struct BoundaryCondition
  {
    int               boundary_id = -1;
    std::string       type        = "none"; ///< none | displacement | point displacement | traction | pressure
    std::vector<double> point;              ///< point displacement: the mesh vertex
    std::vector<bool> components;           ///< displacement: which components are prescribed
    std::vector<std::string> expressions;   ///< dim expressions (one for a pressure)
  };

  struct BoundaryConditionParameters
  {
    static constexpr unsigned int n_slots = 8;
    std::string                    constants; ///< "name=value, ..." shared by all functions
    std::vector<BoundaryCondition> conditions; ///< the active slots

    static void declare(dealii::ParameterHandler &prm);
    void        parse(dealii::ParameterHandler &prm, int dim);
  };

  struct TimeParameters
  {
    double       end_time = 1, initial_step = 0.1, minimum_step = 1e-6, maximum_step = 1;
    double       cutback_factor = 0.5, growth_factor = 1.5;
    unsigned int easy_iterations = 4, maximum_cutbacks = 8;

    static void declare(dealii::ParameterHandler &prm);
    void        parse(dealii::ParameterHandler &prm);
  };

  struct NewtonParameters
  {
    unsigned int maximum_iterations = 20, line_search_steps = 6;
    double       residual_tolerance = 1e-8, absolute_residual_tolerance = 0, displacement_tolerance = 1e-8;
    double       maximum_strain_correction = 0; ///< largest strain change a correction makes anywhere (0: no limit)
    double       strain_correction_growth  = 1; ///< > 1: that limit adapts by this factor (ratio test)
    double       stagnation_tolerance      = 0; ///< > 0: a stagnated |R| below this * |f_int| is accepted
    bool         accept_unrelaxed_points   = true; ///< a step may converge with material points 'not converged'
    bool         refresh_tangent_on_poor_correction = false; ///< fresh material tangents after a poor correction

    static void declare(dealii::ParameterHandler &prm);
    void        parse(dealii::ParameterHandler &prm);
  };

  struct LinearSolverParameters
  {
    std::string  type = "direct"; ///< direct | cg amg
    double       relative_tolerance = 1e-10;
    unsigned int maximum_iterations = 5000;

    static void declare(dealii::ParameterHandler &prm);
    void        parse(dealii::ParameterHandler &prm);
  };

  struct OutputParameters
  {
    std::string  folder = "output/macro";
    unsigned int every  = 1; ///< .pvtu every N steps (0: only the last state)
    bool         write_fields = true;
    bool         print_newton = true;
    unsigned int checkpoint_every  = 0;    ///< checkpoint-NNNNN.h5 every N steps (0: none during the run)
    bool         checkpoint_at_end = true; ///< and one when the run ends or stops
    unsigned int checkpoints_kept  = 2;    ///< older ones of the run are deleted (0: keep all)

    static void declare(dealii::ParameterHandler &prm);
    void        parse(dealii::ParameterHandler &prm);
  };

  /// An exact displacement (manufactured or analytic solution) to report discretization errors.
  struct VerificationParameters
  {
    std::vector<std::string> exact_displacement; ///< empty: no errors computed

    static void declare(dealii::ParameterHandler &prm);
    void        parse(dealii::ParameterHandler &prm, int dim);
  };

  struct Parameters
  {
    int                          dimension = 2;
    GeometryParameters           geometry;
    DiscretizationParameters     discretization;
    BoundaryConditionParameters  boundary_conditions;
    TimeParameters               time;
    NewtonParameters             newton;
    LinearSolverParameters       linear_solver;
    coupling::MaterialParameters material;
    OutputParameters             output;
    VerificationParameters       verification;

    static void declare(dealii::ParameterHandler &prm);
    void        parse(dealii::ParameterHandler &prm);
  };

  /// Splits "e1; e2; ..." into dim expressions (one expression is used for every component).
  std::vector<std::string> split_expressions(const std::string &text, unsigned int n, const std::string &parameter);

  /// 'Boundary conditions/function constants' ("a = 1, b = 2") as names and values, pi included.
  std::map<std::string, double> parse_function_constants(const std::string &text);

  /// The expressions as a function of x, y, (z,) t, evaluated once: a syntax error is an InputError that
  /// names the parameter.
  template <int dim>
  std::unique_ptr<dealii::FunctionParser<dim>> make_function(const std::vector<std::string> &expressions,
                                                             const std::map<std::string, double> &constants,
                                                             const std::string &parameter);
} // namespace fe2dem::macro
