#include <fe2dem/macro/parameters.h>
#include <fe2dem/base/errors.h>

#include <deal.II/base/function_parser.h>
#include <deal.II/base/parameter_handler.h>
#include <deal.II/lac/vector.h>
#include <deal.II/base/utilities.h>

#include <cmath>
#include <sstream>

namespace fe2dem::macro
{
  using dealii::ParameterHandler;
  namespace Patterns = dealii::Patterns;
  using base::InputError;
  using base::require;

  namespace
  {
    std::vector<double> doubles(const std::string &text, unsigned int n, const std::string &parameter)
    {
      const auto          items = dealii::Utilities::split_string_list(text, ',');
      std::vector<double> v;
      for (const auto &s : items)
        {
          double x = 0;
          try
            {
              x = dealii::Utilities::string_to_double(s);
            }
          catch (...)
            {
              throw InputError("'" + parameter + "': '" + s + "' is not a number");
            }
          if (!std::isfinite(x))
            throw InputError("'" + parameter + "': '" + s + "' is not a finite number");
          v.push_back(x);
        }
      if (v.size() < n)
        {
          std::ostringstream m;
          m << "'" << parameter << "' needs " << n << " comma-separated values, got " << v.size() << " ('" << text << "')";
          throw InputError(m.str());
        }
      v.resize(n);
      return v;
    }
  } // namespace

  std::map<std::string, double> parse_function_constants(const std::string &text)
  {
    std::map<std::string, double> c{{"pi", dealii::numbers::PI}};
    for (const auto &item : dealii::Utilities::split_string_list(text, ','))
      {
        const auto eq = item.find('=');
        if (eq == std::string::npos)
          throw InputError("Boundary conditions/function constants: '" + item + "' is not 'name=value'");
        const std::string name = dealii::Utilities::trim(item.substr(0, eq));
        try
          {
            c[name] = dealii::Utilities::string_to_double(dealii::Utilities::trim(item.substr(eq + 1)));
          }
        catch (...)
          {
            throw InputError("Boundary conditions/function constants: the value of '" + name + "' is not a number");
          }
        if (!std::isfinite(c[name]))
          throw InputError("Boundary conditions/function constants: the value of '" + name + "' is not finite");
      }
    return c;
  }

  template <int dim>
  std::unique_ptr<dealii::FunctionParser<dim>> make_function(const std::vector<std::string> &expressions,
                                                             const std::map<std::string, double> &constants,
                                                             const std::string &parameter)
  {
    auto f = std::make_unique<dealii::FunctionParser<dim>>(expressions.size());
    try
      {
        f->initialize(dim == 2 ? "x,y,t" : "x,y,z,t", expressions, constants, true);
        // Parse errors of muparser show up at the first evaluation: evaluate once here.
        dealii::Vector<double> v(expressions.size());
        f->vector_value(dealii::Point<dim>(), v);
      }
    catch (const dealii::ExceptionBase &e)
      {
        std::ostringstream s;
        e.print_info(s);
        std::string msg = s.str();
        while (!msg.empty() && std::isspace(static_cast<unsigned char>(msg.back())))
          msg.pop_back();
        std::string text = expressions.front();
        for (std::size_t k = 1; k < expressions.size(); ++k)
          text += "; " + expressions[k];
        throw InputError(parameter + ": cannot evaluate '" + text + "': " + msg);
      }
    return f;
  }
  template std::unique_ptr<dealii::FunctionParser<2>> make_function<2>(const std::vector<std::string> &,
                                                                       const std::map<std::string, double> &,
                                                                       const std::string &);
  template std::unique_ptr<dealii::FunctionParser<3>> make_function<3>(const std::vector<std::string> &,
                                                                       const std::map<std::string, double> &,
                                                                       const std::string &);

  std::vector<std::string> split_expressions(const std::string &text, unsigned int n, const std::string &parameter)
  {
    auto e = dealii::Utilities::split_string_list(text, ';');
    if (e.size() == 1 && n > 1)
      e.assign(n, e[0]);
    if (e.size() != n)
      {
        std::ostringstream m;
        m << "'" << parameter << "' needs " << n << " expressions separated by ';' (or one for all), got " << e.size()
          << " ('" << text << "')";
        throw InputError(m.str());
      }
    return e;
  }

  void GeometryParameters::declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Geometry");
    prm.declare_entry("type", "box", Patterns::Selection("box|plate with hole|gmsh"),
                      "box: boundary ids 0/1 at x = lower/upper, 2/3 in y, 4/5 in z. plate with hole: a square "
                      "plate centred at the origin with a circular (3D: cylindrical, along z) hole, ids 0/1 in x, 2/3 "
                      "in y, 4 the hole, 5/6 in z. gmsh: the physical tags of the .msh file are the boundary ids.", true);
    prm.declare_entry("lower corner", "0, 0, 0", Patterns::Anything(), "box: lower corner (x, y[, z]) [m]");
    prm.declare_entry("upper corner", "1, 1, 1", Patterns::Anything(), "box: upper corner (x, y[, z]) [m]");
    prm.declare_entry("subdivisions", "1, 1, 1", Patterns::Anything(), "box: cells per direction before refinement");
    prm.declare_entry("hole radius", "0.5", Patterns::Double(0), "plate with hole: radius of the hole [m]");
    prm.declare_entry("plate half width", "1", Patterns::Double(0),
                      "plate with hole: half width of the square around the hole [m] (> hole radius)");
    prm.declare_entry("plate padding", "1", Patterns::Double(0),
                      "plate with hole: width of the band added on every side of that square [m], at most 20 "
                      "half widths; the plate is 2 (half width + padding) wide");
    prm.declare_entry("thickness", "1", Patterns::Double(0), "plate with hole in 3D: extent along z [m]");
    prm.declare_entry("mesh file", "", Patterns::Anything(), "gmsh: path of a .msh file (quadrilaterals/hexahedra)");
    prm.declare_entry("global refinements", "0", Patterns::Integer(0, 12), "uniform refinements of the coarse mesh");
    prm.declare_entry("distortion", "0", Patterns::Double(0, 0.4),
                      "random displacement of interior vertices, a fraction of the local cell size (patch tests)");
    prm.declare_entry("periodic directions", "", Patterns::Anything(),
                      "box: the directions (x, y, z, comma-separated) in which the displacement is periodic, "
                      "u(upper face) = u(lower face) (ids 0/1 for x, 2/3 for y, 4/5 for z); a shear layer is periodic "
                      "in x. Empty: none");
    prm.leave_subsection();
  }

  void GeometryParameters::parse(ParameterHandler &prm, int dim)
  {
    prm.enter_subsection("Geometry");
    type         = prm.get("type");
    lower_corner = doubles(prm.get("lower corner"), dim, "Geometry/lower corner");
    upper_corner = doubles(prm.get("upper corner"), dim, "Geometry/upper corner");
    for (int d = 0; d < dim; ++d)
      if (!(upper_corner[d] > lower_corner[d]))
        throw InputError("Geometry: 'upper corner' must exceed 'lower corner' in every direction");
    subdivisions.clear();
    for (double s : doubles(prm.get("subdivisions"), dim, "Geometry/subdivisions"))
      {
        require(s >= 1 && s <= 1e6 && s == static_cast<unsigned int>(s), "Geometry/subdivisions", s,
                "a positive integer");
        subdivisions.push_back(static_cast<unsigned int>(s));
      }
    {
      // the coarse mesh lives on every rank (p4est refines it, never partitions it)
      double coarse_cells = 1;
      for (const unsigned int s : subdivisions)
        coarse_cells *= s;
      require(coarse_cells <= 1e6, "Geometry/subdivisions", coarse_cells,
              "at most 1e6 coarse cells in all (refine them with 'global refinements')");
    }
    hole_radius        = prm.get_double("hole radius");
    plate_half_width   = prm.get_double("plate half width");
    plate_padding      = prm.get_double("plate padding");
    thickness          = prm.get_double("thickness");
    mesh_file          = prm.get("mesh file");
    global_refinements = prm.get_integer("global refinements");
    distortion         = prm.get_double("distortion");
    periodic_directions.clear();
    for (const std::string &name : dealii::Utilities::split_string_list(prm.get("periodic directions")))
      {
        const std::string axes = dim == 2 ? "xy" : "xyz";
        const auto        at   = axes.find(name);
        if (name.size() != 1 || at == std::string::npos)
          throw InputError("Geometry/periodic directions: '" + name + "' is not one of " +
                           (dim == 2 ? "x, y" : "x, y, z"));
        if (type != "box")
          throw InputError("Geometry/periodic directions: only a box has the matching faces it needs (type = " + type + ")");
        periodic_directions.push_back(static_cast<unsigned int>(at));
      }
    if (type == "plate with hole")
      {
        require(hole_radius > 0 && hole_radius < plate_half_width, "Geometry/hole radius", hole_radius,
                "in (0, plate half width)");
        // deal.II meshes the padding with cells of the plate's size: (padding / half width)^2 of them per
        // corner (issue 28: a padding of 1e300 hung --check, 100 took 12 s and 1.1 GB)
        require(plate_padding > 0 && plate_padding <= 20 * plate_half_width, "Geometry/plate padding", plate_padding,
                "in (0, 20 x plate half width]");
        require(thickness > 0, "Geometry/thickness", thickness, "> 0");
      }
    if (type == "gmsh" && mesh_file.empty())
      throw InputError("Geometry/mesh file: a .msh file is needed for type = gmsh");
    prm.leave_subsection();
  }

  void DiscretizationParameters::declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Finite element");
    prm.declare_entry("degree", "1", Patterns::Integer(1, 4), "polynomial degree of the FE_Q displacement");
    prm.declare_entry("quadrature points", "0", Patterns::Integer(0, 8),
                      "Gauss points per direction (0: degree + 1); every one is a material point");
    prm.declare_entry("volumetric strain", "pointwise", Patterns::Selection("pointwise|cell mean"),
                      "cell mean: every Gauss point of a cell takes the cell's mean volumetric strain (B-bar, mean "
                      "dilatation; with finite strain F-bar, F (J_mean / J)^(1/dim)), which keeps Q1 from locking under "
                      "isochoric flow (plasticity, critical state)");
    prm.declare_entry("kinematics", "small strain", Patterns::Selection("small strain|finite strain"),
                      "finite strain: total Lagrangian; each material point gets F = I + Grad u and returns the first "
                      "Piola-Kirchhoff stress and dP/dF; tractions are per reference area, pressures follow the "
                      "deformed surface; stress outputs are Cauchy, strain outputs log V");
    prm.declare_entry("second gradient modulus", "0", Patterns::Double(0),
                      "D [Pa m^2]: > 0 adds the "
                      "local second-gradient model (Chambon, Caillerie & Matsushima 2001; Matsushima, Chambon & "
                      "Caillerie 2002), a relaxed gradient psi (FE_Q of degree - 1) tied to Grad u by a Lagrange "
                      "multiplier (FE_Q of degree - 1 too) and the double stress D Grad psi; it regularizes softening, "
                      "a localized zone about 2 pi sqrt(D / |softening modulus|) wide. Needs degree >= 2, small "
                      "strain and the direct solver; no double tractions on the boundary. 0: the first-gradient model");
    prm.declare_entry("second gradient penalty", "0", Patterns::Double(0),
                      "beta [Pa] of an added energy beta/2 |Grad u - psi|^2 (augmented Lagrangian, with D > 0): it "
                      "vanishes where psi = Grad u and stiffens the modes of Grad u within an element that the "
                      "multiplier does not see, which a softening material localizes in otherwise; of the order "
                      "of the material's elastic shear modulus");
    prm.leave_subsection();
  }

  void DiscretizationParameters::parse(ParameterHandler &prm)
  {
    prm.enter_subsection("Finite element");
    degree            = prm.get_integer("degree");
    quadrature_points = prm.get_integer("quadrature points");
    mean_dilatation   = prm.get("volumetric strain") == "cell mean";
    finite_strain     = prm.get("kinematics") == "finite strain";
    second_gradient_modulus = prm.get_double("second gradient modulus");
    second_gradient_penalty = prm.get_double("second gradient penalty");
    if (second_gradient_modulus > 0 && degree < 2)
      throw InputError("Finite element/second gradient modulus > 0 needs degree >= 2 (the displacement is FE_Q of the "
                       "degree, the relaxed gradient and the multiplier FE_Q of degree - 1); degree = " +
                       std::to_string(degree));
    if (second_gradient_modulus > 0 && !(second_gradient_penalty > 0))
      throw InputError("Finite element/second gradient modulus > 0 needs second gradient penalty > 0: without it a "
                       "softening material localizes in the modes of Grad u within an element that the multiplier "
                       "does not see (take the order of the material's elastic shear modulus)");
    if (second_gradient_modulus > 0 && finite_strain)
      throw InputError("Finite element/second gradient modulus > 0 is small strain only: kinematics = finite strain is "
                       "not implemented with it");
    prm.leave_subsection();
  }

  void BoundaryConditionParameters::declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Boundary conditions");
    prm.declare_entry("function constants", "", Patterns::Anything(),
                      "constants for every expression of this section and of Verification, 'name=value, ...'");
    for (unsigned int k = 1; k <= n_slots; ++k)
      {
        prm.enter_subsection("Boundary " + std::to_string(k));
        prm.declare_entry("boundary id", "-1", Patterns::Integer(-1, 255), "boundary id this applies to (-1: unused)");
        prm.declare_entry("type", "none", Patterns::Selection("none|displacement|point displacement|traction|pressure"),
                          "displacement: the listed components are prescribed on the boundary; point displacement: "
                          "on the mesh vertex at 'point' (boundary id: a label for the reaction columns), e.g. to "
                          "remove a rigid-body mode; traction: a force per area vector "
                          "[Pa]; pressure: a normal pressure [Pa], positive pushing into the body");
        prm.declare_entry("point", "", Patterns::Anything(), "point displacement: coordinates x, y[, z] of a mesh vertex");
        prm.declare_entry("components", "all", Patterns::Anything(),
                          "displacement: the prescribed components, 'all' or a list of x, y, z");
        prm.declare_entry("function", "0", Patterns::Anything(),
                          "expressions of x, y, (z,) t separated by ';', one per component (or one for all); a "
                          "pressure takes one expression (deal.II FunctionParser syntax)");
        prm.leave_subsection();
      }
    prm.leave_subsection();
  }

  void BoundaryConditionParameters::parse(ParameterHandler &prm, int dim)
  {
    prm.enter_subsection("Boundary conditions");
    constants = prm.get("function constants");
    conditions.clear();
    for (unsigned int k = 1; k <= n_slots; ++k)
      {
        const std::string where = "Boundary conditions/Boundary " + std::to_string(k);
        prm.enter_subsection("Boundary " + std::to_string(k));
        BoundaryCondition c;
        c.boundary_id = prm.get_integer("boundary id");
        c.type        = prm.get("type");
        if (c.boundary_id >= 0 && c.type != "none")
          {
            c.components.assign(dim, false);
            const std::string comps = prm.get("components");
            if (comps == "all")
              c.components.assign(dim, true);
            else
              for (const auto &name : dealii::Utilities::split_string_list(comps, ','))
                {
                  const int d = name == "x" ? 0 : name == "y" ? 1 : name == "z" ? 2 : -1;
                  if (d < 0 || d >= dim)
                    throw InputError(where + "/components: '" + name + "' is not a component of a " +
                                     std::to_string(dim) + "D displacement (use all, or x, y" + (dim == 3 ? ", z)" : ")"));
                  c.components[d] = true;
                }
            c.expressions = split_expressions(prm.get("function"), c.type == "pressure" ? 1 : dim, where + "/function");
            if (c.type == "point displacement")
              c.point = doubles(prm.get("point"), dim, where + "/point");
            conditions.push_back(c);
          }
        else // an unused slot's function is not built: it is still checked, as a typo's
          {
            const auto e = dealii::Utilities::split_string_list(prm.get("function"), ';');
            const auto checked = e.empty() ? std::vector<std::string>{""} : e;
            if (dim == 2)
              make_function<2>(checked, parse_function_constants(constants), where + "/function");
            else
              make_function<3>(checked, parse_function_constants(constants), where + "/function");
          }
        prm.leave_subsection();
      }
    // One displacement component of one boundary id is prescribed once.
    for (std::size_t a = 0; a < conditions.size(); ++a)
      for (std::size_t b = a + 1; b < conditions.size(); ++b)
        if (conditions[a].boundary_id == conditions[b].boundary_id && conditions[a].type == "displacement" &&
            conditions[b].type == "displacement")
          for (int d = 0; d < dim; ++d)
            if (conditions[a].components[d] && conditions[b].components[d])
              throw InputError("Boundary conditions: boundary id " + std::to_string(conditions[a].boundary_id) +
                               " has its " + std::string(1, "xyz"[d]) + " displacement prescribed twice");
    prm.leave_subsection();
  }

  void TimeParameters::declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Time");
    prm.declare_entry("end time", "1", Patterns::Double(0), "pseudo-time at the end of the loading [s]; load factor = t / end time");
    prm.declare_entry("initial step", "0.1", Patterns::Double(0), "first time step");
    prm.declare_entry("minimum step", "1e-6", Patterns::Double(0), "a step cut below this ends the run");
    prm.declare_entry("maximum step", "1", Patterns::Double(0), "the step never grows beyond this");
    prm.declare_entry("cutback factor", "0.5", Patterns::Double(0, 1), "step multiplier after a failed step");
    prm.declare_entry("growth factor", "1.5", Patterns::Double(1), "step multiplier after an easy step");
    prm.declare_entry("easy iterations", "4", Patterns::Integer(1), "a step converging within this many Newton iterations is easy");
    prm.declare_entry("maximum cutbacks", "8", Patterns::Integer(0), "successive cuts allowed for one step");
    prm.leave_subsection();
  }

  void TimeParameters::parse(ParameterHandler &prm)
  {
    prm.enter_subsection("Time");
    end_time         = prm.get_double("end time");
    initial_step     = prm.get_double("initial step");
    minimum_step     = prm.get_double("minimum step");
    maximum_step     = prm.get_double("maximum step");
    cutback_factor   = prm.get_double("cutback factor");
    growth_factor    = prm.get_double("growth factor");
    easy_iterations  = prm.get_integer("easy iterations");
    maximum_cutbacks = prm.get_integer("maximum cutbacks");
    prm.leave_subsection();
    require(end_time > 0, "Time/end time", end_time, "> 0");
    require(initial_step > 0 && initial_step <= end_time, "Time/initial step", initial_step, "in (0, end time]");
    require(maximum_step >= initial_step, "Time/maximum step", maximum_step, ">= initial step");
    require(minimum_step > 0 && minimum_step <= initial_step, "Time/minimum step", minimum_step, "in (0, initial step]");
    require(cutback_factor > 0 && cutback_factor < 1, "Time/cutback factor", cutback_factor, "in (0, 1)");
  }

  void NewtonParameters::declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Newton");
    prm.declare_entry("maximum iterations", "20", Patterns::Integer(1), "Newton iterations per step before a cutback");
    prm.declare_entry("residual tolerance", "1e-8", Patterns::Double(0),
                      "converged when |residual| <= this * |internal force| (free dofs vs all dofs, l2 norms)");
    prm.declare_entry("absolute residual tolerance", "0", Patterns::Double(0),
                      "or when |residual| <= this [N] (for loads that vanish)");
    prm.declare_entry("displacement tolerance", "1e-8", Patterns::Double(0),
                      "and the last correction |du| <= this * |u|");
    prm.declare_entry("line search steps", "6", Patterns::Integer(0, 30),
                      "halvings of a correction that does not decrease the residual (0: full steps always)");
    prm.declare_entry("maximum strain correction", "0", Patterns::Double(0),
                      "a correction (not the predictor, which carries the boundary increment) that changes the strain "
                      "of some quadrature point by more than this (Frobenius norm) is scaled down to it: a trust "
                      "region for materials that fail under large trial strains (an RVE comes apart); 0: no limit");
    prm.declare_entry("strain correction growth", "1", Patterns::Double(1),
                      "1: the maximum strain correction is a fixed limit; > 1: it is the limit a step starts with, "
                      "multiplied by this after a limited correction that achieved at least half of the residual "
                      "decrease the linearization predicts, divided by it after one that achieved less than a "
                      "quarter or was halved by the line search, and kept within 1/16 to 4 times its start");
    prm.declare_entry("stagnation tolerance", "0", Patterns::Double(0),
                      "a correction that does not decrease |residual| even after every line-search halving "
                      "(the material's noise floor: relaxed DEM RVE stresses), or maximum iterations of corrections "
                      "that decrease it too little, end the step at its best iterate as converged if "
                      "|residual| <= this * |internal force| (and the displacement test holds); 0: never");
    prm.declare_entry("refresh tangent after a poor correction", "false", Patterns::Bool(),
                      "true: after a correction that the line search had to shorten, or that achieved less than a "
                      "quarter of the residual decrease its linearization predicts, the material tangents are "
                      "computed afresh at the accepted iterate (with Material/DEM RVE/tangent = modified newton: "
                      "new probes then, instead of once per step only); false: the tangent strategy alone decides");
    prm.declare_entry("not converged material points", "accept", Patterns::Selection("accept|iterate"),
                      "accept: a step converges even if some material points report 'not converged' (a DEM RVE "
                      "whose relaxation hit its step cap; counted in history.csv); iterate: such a step is not "
                      "converged, Newton goes on and cuts the step back if they stay");
    prm.leave_subsection();
  }

  void NewtonParameters::parse(ParameterHandler &prm)
  {
    prm.enter_subsection("Newton");
    maximum_iterations          = prm.get_integer("maximum iterations");
    residual_tolerance          = prm.get_double("residual tolerance");
    absolute_residual_tolerance = prm.get_double("absolute residual tolerance");
    displacement_tolerance      = prm.get_double("displacement tolerance");
    line_search_steps           = prm.get_integer("line search steps");
    maximum_strain_correction   = prm.get_double("maximum strain correction");
    strain_correction_growth    = prm.get_double("strain correction growth");
    stagnation_tolerance        = prm.get_double("stagnation tolerance");
    accept_unrelaxed_points     = prm.get("not converged material points") == "accept";
    refresh_tangent_on_poor_correction = prm.get_bool("refresh tangent after a poor correction");
    prm.leave_subsection();
    require(residual_tolerance > 0 || absolute_residual_tolerance > 0, "Newton/residual tolerance", residual_tolerance,
            "> 0 (or an absolute residual tolerance > 0)");
    // relative tolerances of 1 or more accept any iterate; a displacement tolerance of 0 none after the first
    // (issue 28: both passed --check)
    require(residual_tolerance < 1, "Newton/residual tolerance", residual_tolerance, "below 1 (relative)");
    require(stagnation_tolerance < 1, "Newton/stagnation tolerance", stagnation_tolerance, "below 1 (relative)");
    require(displacement_tolerance > 0, "Newton/displacement tolerance", displacement_tolerance, "> 0 (relative)");
  }

  void LinearSolverParameters::declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Linear solver");
    prm.declare_entry("type", "direct", Patterns::Selection("direct|cg amg"),
                      "direct: Trilinos Amesos (KLU), for small problems; cg amg: conjugate gradients with Trilinos "
                      "ML algebraic multigrid (rigid-body modes as near-null space), for large ones");
    prm.declare_entry("relative tolerance", "1e-10", Patterns::Double(0), "cg amg: residual reduction, (0, 1)");
    prm.declare_entry("maximum iterations", "5000", Patterns::Integer(1), "cg amg: iterations before the step is cut");
    prm.leave_subsection();
  }

  void LinearSolverParameters::parse(ParameterHandler &prm)
  {
    prm.enter_subsection("Linear solver");
    type               = prm.get("type");
    relative_tolerance = prm.get_double("relative tolerance");
    maximum_iterations = prm.get_integer("maximum iterations");
    prm.leave_subsection();
    // 0 is never reached and a reduction of 1 or more returns at once (issue 28: both passed --check)
    base::require(relative_tolerance > 0 && relative_tolerance < 1, "Linear solver/relative tolerance",
                  relative_tolerance, "in (0, 1)");
  }

  void OutputParameters::declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Output");
    prm.declare_entry("folder", "output/macro", Patterns::Anything(), "where history.csv, newton.csv and the fields go");
    prm.declare_entry("every", "1", Patterns::Integer(0), ".pvtu fields every N steps (0: only the final state)");
    prm.declare_entry("fields", "true", Patterns::Bool(), "write .pvtu/.pvd fields for ParaView");
    prm.declare_entry("print newton iterations", "true", Patterns::Bool(), "print every Newton residual on rank 0");
    prm.declare_entry("checkpoint every", "0", Patterns::Integer(0),
                      "write the two-scale state (mesh cells, displacement, load step, every material-point state, "
                      "the history so far) to checkpoint-NNNNN.h5 every N steps (0: none during the run); continue with "
                      "fe2dem case.prm --restart FILE");
    prm.declare_entry("checkpoint at end", "true", Patterns::Bool(),
                      "also write a checkpoint when the run ends, completed or stopped at its last converged state");
    prm.declare_entry("checkpoints kept", "2", Patterns::Integer(0),
                      "older checkpoints of the run are deleted beyond this many (0: keep all)");
    prm.leave_subsection();
  }

  void OutputParameters::parse(ParameterHandler &prm)
  {
    prm.enter_subsection("Output");
    folder       = prm.get("folder");
    every        = prm.get_integer("every");
    write_fields = prm.get_bool("fields");
    print_newton = prm.get_bool("print newton iterations");
    checkpoint_every  = prm.get_integer("checkpoint every");
    checkpoint_at_end = prm.get_bool("checkpoint at end");
    checkpoints_kept  = prm.get_integer("checkpoints kept");
    prm.leave_subsection();
    if (folder.empty())
      throw InputError("Output/folder must not be empty");
  }

  void VerificationParameters::declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Verification");
    prm.declare_entry("exact displacement", "", Patterns::Anything(),
                      "expressions of x, y, (z,) t separated by ';' (constants from Boundary conditions): when set, "
                      "history.csv reports the L2 and H1-seminorm errors of the displacement");
    prm.leave_subsection();
  }

  void VerificationParameters::parse(ParameterHandler &prm, int dim)
  {
    prm.enter_subsection("Verification");
    const std::string text = prm.get("exact displacement");
    exact_displacement.clear();
    if (!text.empty())
      exact_displacement = split_expressions(text, dim, "Verification/exact displacement");
    prm.leave_subsection();
  }

  void Parameters::declare(ParameterHandler &prm)
  {
    prm.declare_entry("dimension", "2", Patterns::Integer(2, 3), "2 (plane strain) or 3", true);
    GeometryParameters::declare(prm);
    DiscretizationParameters::declare(prm);
    BoundaryConditionParameters::declare(prm);
    TimeParameters::declare(prm);
    NewtonParameters::declare(prm);
    LinearSolverParameters::declare(prm);
    coupling::MaterialParameters::declare(prm);
    OutputParameters::declare(prm);
    VerificationParameters::declare(prm);
  }

  void Parameters::parse(ParameterHandler &prm)
  {
    dimension = prm.get_integer("dimension");
    geometry.parse(prm, dimension);
    discretization.parse(prm);
    boundary_conditions.parse(prm, dimension);
    time.parse(prm);
    newton.parse(prm);
    linear_solver.parse(prm);
    if (discretization.second_gradient_modulus > 0 && linear_solver.type != "direct")
      throw InputError("Linear solver/type = " + linear_solver.type + " cannot solve the saddle point of Finite "
                       "element/second gradient modulus > 0 (the multiplier's block is zero): use type = direct");
    material.parse(prm);
    output.parse(prm);
    verification.parse(prm, dimension);
  }
} // namespace fe2dem::macro
