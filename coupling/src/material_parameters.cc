#include <fe2dem/coupling/analytic_materials.h>
#include <fe2dem/coupling/material_parameters.h>
#include <fe2dem/micro/types.h>

#include <deal.II/base/function_parser.h>
#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/utilities.h>

#include <sstream>

namespace fe2dem::coupling
{
  using dealii::ParameterHandler;
  using dealii::Patterns::Anything;
  using dealii::Patterns::Bool;
  using dealii::Patterns::Double;
  using dealii::Patterns::Selection;

  namespace
  {
    Eigen::MatrixXd parse_matrix(const std::string &text, int n);

    /// The function of x, y, z of the parameter `name` (its prm path), or an InputError naming it.
    std::shared_ptr<dealii::FunctionParser<3>> position_function(const std::string &name, const std::string &text)
    {
      auto f = std::make_shared<dealii::FunctionParser<3>>(1);
      try
        {
          f->initialize("x,y,z", text, {{"pi", dealii::numbers::PI}});
          f->value(dealii::Point<3>()); // muparser reports a syntax error at the first evaluation
        }
      catch (const dealii::ExceptionBase &)
        {
          throw base::InputError(name + ": cannot evaluate '" + text + "' as an expression of x, y, z");
        }
      return f;
    }

    template <int dim>
    std::unique_ptr<MaterialEvaluator<dim>> create_linear_elastic(const MaterialParameters &m, MPI_Comm, PointStates)
    {
      return std::make_unique<LinearElasticMaterial<dim>>(isotropic_voigt_stiffness<dim>(m.youngs_modulus, m.poisson_ratio));
    }
    template <int dim>
    std::unique_ptr<MaterialEvaluator<dim>> create_anisotropic_elastic(const MaterialParameters &m, MPI_Comm, PointStates)
    {
      return std::make_unique<LinearElasticMaterial<dim>>(parse_matrix(m.stiffness_matrix, n_voigt<dim>));
    }
    template <int dim>
    std::unique_ptr<MaterialEvaluator<dim>> create_neo_hookean(const MaterialParameters &m, MPI_Comm, PointStates)
    {
      return std::make_unique<NeoHookeanMaterial<dim>>(m.youngs_modulus, m.poisson_ratio);
    }
    template <int dim>
    std::unique_ptr<MaterialEvaluator<dim>> create_von_mises(const MaterialParameters &m, MPI_Comm, PointStates)
    {
      const VonMisesParameters vm{m.youngs_modulus, m.poisson_ratio, m.yield_stress, m.hardening_modulus,
                                  m.residual_yield_stress};
      if (dealii::Utilities::trim(m.yield_stress_factor) == "1")
        return std::make_unique<VonMisesMaterial<dim>>(vm);
      const auto f = position_function("Material/yield stress factor", m.yield_stress_factor);
      return std::make_unique<VonMisesMaterial<dim>>(
        vm, [f](const std::array<double, 3> &x) { return f->value(dealii::Point<3>(x[0], x[1], x[2])); });
    }
    template <int dim>
    std::unique_ptr<MaterialEvaluator<dim>> create_dem_rve(const MaterialParameters &m, MPI_Comm comm, PointStates states)
    {
      return make_dem_rve_material<dim>(m.dem, comm, states);
    }

    /// A macro material: its name in Material/model, what it is, and its factory in 2D and 3D.
    struct MaterialModel
    {
      const char *name;
      const char *description;
      std::unique_ptr<MaterialEvaluator<2>> (*create_2d)(const MaterialParameters &, MPI_Comm, PointStates);
      std::unique_ptr<MaterialEvaluator<3>> (*create_3d)(const MaterialParameters &, MPI_Comm, PointStates);
    };
#define FE2DEM_MATERIAL_MODEL(name, description, factory) {name, description, &factory<2>, &factory<3>}
    /// The macro materials. A new one is its class (a MaterialEvaluator, or a Point that LocalPool or
    /// PointPool serves), its parameters in declare/parse, and one row here.
    constexpr MaterialModel material_models[] = {
      FE2DEM_MATERIAL_MODEL("linear elastic", "isotropic (Young's modulus, Poisson's ratio)", create_linear_elastic),
      FE2DEM_MATERIAL_MODEL("anisotropic elastic", "the Voigt stiffness matrix below", create_anisotropic_elastic),
      FE2DEM_MATERIAL_MODEL("neo-hookean",
                            "compressible hyperelastic (Young's modulus, Poisson's ratio at small strain; Bonet & "
                            "Wood 2008, Sec. 6.4.3), for finite strain",
                            create_neo_hookean),
      FE2DEM_MATERIAL_MODEL("von mises", "J2 plasticity with linear isotropic hardening (Simo & Hughes 1998, Box 3.2)",
                            create_von_mises),
      FE2DEM_MATERIAL_MODEL("dem rve", "a periodic DEM RVE at every quadrature point (subsection DEM RVE)", create_dem_rve),
    };
#undef FE2DEM_MATERIAL_MODEL
  } // namespace

  void MaterialParameters::declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Material");
    std::string names, documentation = "Constitutive model at every quadrature point. ";
    for (const auto &m : material_models)
      {
        names += (names.empty() ? "" : "|") + std::string(m.name);
        documentation += (&m == material_models ? "'" : "; '") + std::string(m.name) + "': " + m.description;
      }
    prm.declare_entry("model", "linear elastic", Selection(names), documentation + ". 2D is plane strain.", true);
    prm.declare_entry("Young's modulus", "1e9", Double(), "E [Pa] (linear elastic, neo-hookean, von mises)");
    prm.declare_entry("Poisson's ratio", "0.3", Double(), "nu in (-1, 0.5) (linear elastic, neo-hookean, von mises)");
    prm.declare_entry("stiffness matrix", "", Anything(),
                      "Voigt stiffness [Pa], rows separated by ';', symmetric positive definite. Order 3D: xx, yy, "
                      "zz, yz, xz, xy (6 x 6); 2D plane strain: xx, yy, xy (3 x 3); engineering shear strains.");
    prm.declare_entry("yield stress", "1e6", Double(), "initial uniaxial yield stress [Pa] (von mises)");
    prm.declare_entry("hardening modulus", "0", Double(),
                      "linear isotropic hardening H [Pa]: yield stress = initial + H * equivalent plastic strain; "
                      "H < 0 (above -3 shear modulus): linear softening down to the residual yield stress");
    prm.declare_entry("residual yield stress", "0", Double(),
                      "von mises with H < 0: the yield stress softens to this and stays [Pa]");
    prm.declare_entry("yield stress factor", "1", Anything(),
                      "von mises: an expression of x, y, z (> 0) that scales the yield and residual yield stresses at "
                      "each material point, e.g. an imperfection '1 - 0.01 * (abs(y - 0.5) < 0.02)'");
    prm.enter_subsection("DEM RVE");
    DemRveParameters::declare(prm);
    prm.leave_subsection();
    prm.leave_subsection();
  }

  void MaterialParameters::parse(ParameterHandler &prm)
  {
    prm.enter_subsection("Material");
    model             = prm.get("model");
    youngs_modulus    = prm.get_double("Young's modulus");
    poisson_ratio     = prm.get_double("Poisson's ratio");
    stiffness_matrix  = prm.get("stiffness matrix");
    yield_stress      = prm.get_double("yield stress");
    hardening_modulus = prm.get_double("hardening modulus");
    residual_yield_stress = prm.get_double("residual yield stress");
    yield_stress_factor   = prm.get("yield stress factor");
    if (model != "von mises") // unused there, a typo all the same (von mises parses it when it is created)
      position_function("Material/yield stress factor", yield_stress_factor);
    prm.enter_subsection("DEM RVE");
    if (model == "dem rve")
      dem.parse(prm);
    else // unused there, a typo all the same
      position_function("Material/DEM RVE/friction factor", prm.get("friction factor"));
    prm.leave_subsection();
    prm.leave_subsection();
  }

  namespace
  {
    Eigen::MatrixXd parse_matrix(const std::string &text, int n)
    {
      const auto rows = dealii::Utilities::split_string_list(text, ';');
      if (static_cast<int>(rows.size()) != n)
        {
          std::ostringstream s;
          s << "Material/stiffness matrix: expected " << n << " rows separated by ';', got " << rows.size();
          throw base::InputError(s.str());
        }
      Eigen::MatrixXd m(n, n);
      for (int i = 0; i < n; ++i)
        {
          const auto entries = dealii::Utilities::split_string_list(rows[i], ',');
          if (static_cast<int>(entries.size()) != n)
            {
              std::ostringstream s;
              s << "Material/stiffness matrix: row " << i + 1 << " has " << entries.size() << " entries, expected " << n;
              throw base::InputError(s.str());
            }
          for (int j = 0; j < n; ++j)
            {
              try
                {
                  m(i, j) = dealii::Utilities::string_to_double(entries[j]);
                }
              catch (...)
                {
                  throw base::InputError("Material/stiffness matrix: '" + entries[j] + "' is not a number");
                }
            }
        }
      return m;
    }
  } // namespace

  void DemRveParameters::declare(ParameterHandler &prm)
  {
    using dealii::Patterns::Integer;
    prm.declare_entry("packing", "generate", Selection("generate|file"),
                      "generate: a lattice gas compacted to the preparation pressure by servo control of the cell; "
                      "file: a fe2dem packing file (e.g. prepared_packing.txt of fe2dem-rve), used as it is");
    prm.declare_entry("packing file", "", Anything(), "file: the packing");
    prm.declare_entry("initialisation", "one packing", Selection("one packing|ensemble|per point"),
                      "generate: one packing copied to every point, an ensemble of packings (seed + 1000 k) assigned "
                      "by the point id, or a packing per point with its own seed");
    prm.declare_entry("ensemble size", "4", Integer(1), "ensemble: number of packings");
    prm.declare_entry("ensemble block size", "0", Double(0),
                      "ensemble: 0 draws a point's packing from its id, so the pattern changes with the mesh; "
                      "b > 0 [m] draws it from the block floor(x / b) of a grid from the origin, the same on "
                      "every mesh (points in one block share a packing)");
    prm.declare_entry("number of particles", "400", Integer(2), "generate: particles per RVE");
    prm.declare_entry("minimum radius", "0.9e-3", Double(0), "generate: radii uniform in [min, max] [m]");
    prm.declare_entry("maximum radius", "1.1e-3", Double(0), "generate: [m]");
    prm.declare_entry("gas packing fraction", "0.3", Double(0.01, 0.6), "generate: packing fraction of the gas");
    prm.declare_entry("seed", "1", Integer(0), "generate: random seed");
    prm.declare_entry("preparation pressure", "1e5", Double(0),
                      "generate: isotropic pressure of the compaction [Pa]; it is the initial stress of every point, "
                      "so the macro boundary tractions should match it for a start in equilibrium");
    prm.declare_entry("compaction friction", "0", Double(0), "generate: friction during compaction (0: dense)");
    prm.declare_entry("compaction local damping", "0.2", Double(0, 0.99), "generate: Cundall damping of the compaction");
    prm.declare_entry("loading local damping", "0.1", Double(0, 0.99), "Cundall damping while driven by the macro strain");
    prm.declare_entry("friction factor", "1", Anything(),
                      "an expression of x, y, z (>= 0) that scales the contact law's friction coefficient at each "
                      "material point, e.g. a weak zone that places a shear band "
                      "'1 - 0.3 * exp(-((x - 0.025)^2 + (y - 0.05)^2) / 0.01^2)'; 1: every point the same");
    prm.declare_entry("when the packing comes apart", "cut back", Selection("cut back|stress free|relaxed stress"),
                      "an answer whose packing has no load-bearing network left (no contacts, Z_m below dim + 1, or "
                      "fewer than half the particles in the network): cut back fails it, so that the macro step "
                      "is cut back; stress free answers sigma = 0 with a zero tangent (a granular point below "
                      "jamming carries no stress); relaxed stress answers the stress its contacts still carry "
                      "(continuous at the threshold, 0 with no contact left) with the usual tangent; both count "
                      "it as points_apart in history.csv and commit the state");
    prm.declare_entry("contact law", "linear", Selection(micro::contact_law_names()),
                      "contact law of subsection Contact law");
    prm.enter_subsection("Contact law");
    micro::declare_contact_laws(prm);
    prm.leave_subsection();
    micro::IntegrationParameters::declare(prm);
    prm.declare_entry("loading steps", "2000", Integer(1), "DEM steps from the converged to the trial strain");
    prm.declare_entry("cell deformation", "I + strain", Selection("I + strain|exp(strain)"),
                      "the RVE cell is driven to F = I + eps, or to exp(eps): det F = exp(tr eps), equal volumetric "
                      "strains give equal RVE volumes at any strain (the same to first order)");
    prm.declare_entry("loading strain rate", "0", Double(0),
                      "> 0: instead of loading steps, the steps in which the largest strain component of the "
                      "increment changes at this rate [1/s] (the same inertial number for every increment)");
    prm.declare_entry("loading inertial number", "0", Double(0),
                      "> 0: instead of loading steps, the steps of the rate g at which the drive's inertial number "
                      "I = g d sqrt(rho / p) is this (d the mean diameter, p the pressure of the converged state; "
                      "quasi-static below about 1e-3), 'loading steps' at most and where p <= 0");
    prm.declare_entry("trial start", "converged state", Selection("converged state|last trial"),
                      "where each Newton trial drives the RVE from: the converged state of the last load step "
                      "(every trial the whole increment), or the last trial of this step (only the change of "
                      "strain since it: cheap corrections with a loading strain rate or inertial number; the "
                      "strain path inside the step then follows the Newton iterates)");
    prm.declare_entry("trial predictor", "none", Selection("none|relaxed network"),
                      "relaxed network: each drive starts the particles on the non-affine motion that the contact "
                      "network of its starting state predicts for the increment (sliding contacts sliding; taken "
                      "off at the drive's end), so that the dynamics relaxes only what the linear network does not "
                      "foresee; none: the particles start at rest");
    prm.declare_entry("unbalanced force tolerance", "0.01", Double(0), "relaxation ends below this unbalanced-force ratio ...");
    prm.declare_entry("kinetic energy ratio tolerance", "1e-4", Double(0), "... and kinetic/elastic energy below this");
    prm.declare_entry("maximum relaxation steps", "20000", Integer(0), "relaxation cap per evaluation (then 'not converged')");
    prm.declare_entry("tangent", "full newton", Selection("full newton|modified newton|affine|relaxed"),
                      "full newton: finite-difference probes at every Newton iteration; modified newton: once per "
                      "load step, at the converged state; affine: the affine (Voigt) contact stiffness of the RVE, "
                      "sliding contacts included, no probes (cheap, stiffer than the response); relaxed: the "
                      "stiffness of the RVE's contact network with its particles in equilibrium (continuumization "
                      "paper eq. 42), sliding contacts kept sliding, at every Newton iteration, no probes (probes "
                      "where it has none: rolling resistance, no contacts; history.csv counts both)");
    prm.declare_entry("finite differences", "forward", Selection("forward|central"),
                      "forward: dim (dim+1)/2 probes, O(h); central: twice as many, O(h^2), and the forward/backward "
                      "difference is reported as the tangent noise");
    prm.declare_entry("rebalance every", "1", Integer(0),
                      "reassign the RVEs to ranks by their measured cost every N load steps, moving their states "
                      "(longest processing time first, for the rank that finishes first; kept while within 5 % of "
                      "the mean); 0: never");
    prm.declare_entry("probe size", "1e-3", Double(0),
                      "strain perturbation h of the probes; above the noise of the relaxed RVE stress (h C >> the "
                      "unbalanced-force tolerance times the pressure)");
    prm.declare_entry("probe excitation threshold", "0", Double(0, 1),
                      "> 0: a finite-difference tangent probes only the strain directions that the macro problem "
                      "excites at the point: those whose component of the point's strain is at least this fraction "
                      "of its largest; the others take the affine tangent's columns (history.csv: "
                      "unexcited_probe_directions). 0: every direction is probed");
    prm.declare_entry("skip quiet points", "false", Bool(),
                      "true: a trial whose strain increment keeps the RVE's contact network elastic (no contact "
                      "within the margin of its Coulomb limit or of opening, no gap closing, by the network's linear "
                      "response) is answered by that network, sigma_c + C : d eps, with its tangent and no DEM run; "
                      "the RVE runs once to the converged strain at the end of the step (history.csv: quiet_answers, "
                      "and quiet_violations where that run's stress differs by more than the quiet point tolerance)");
    prm.declare_entry("quiet point margin", "0.1", Double(0, 1),
                      "m of 'skip quiet points': every contact keeps f_n >= m f_n0 and |f_t| <= (1 - m) mu f_n, every "
                      "gap m of itself");
    prm.declare_entry("quiet point tolerance", "0.01", Double(0),
                      "a quiet answer whose stress differs from the DEM run's at the end of the step by more than this "
                      "(relative, Frobenius norm) is counted in quiet_violations");
    prm.declare_entry("tangent eigenvalue floor", "0.02", Double(0, 1),
                      "raise the eigenvalues of the symmetric part of each FD tangent to at least this fraction of "
                      "its largest one (0: off). Past the peak the probed tangent is near singular and noisy and "
                      "Newton corrections pull RVEs apart; the raised matrix changes the convergence rate, not the "
                      "converged state. history.csv counts them (raised_tangents)");
  }

  void DemRveParameters::parse(ParameterHandler &prm)
  {
    packing              = prm.get("packing");
    packing_file         = prm.get("packing file");
    initialisation       = prm.get("initialisation");
    ensemble_size        = prm.get_integer("ensemble size");
    ensemble_block_size  = prm.get_double("ensemble block size");
    n_particles          = prm.get_integer("number of particles");
    r_min                = prm.get_double("minimum radius");
    r_max                = prm.get_double("maximum radius");
    gas_fraction         = prm.get_double("gas packing fraction");
    seed                 = prm.get_integer("seed");
    preparation_pressure = prm.get_double("preparation pressure");
    compaction_friction  = prm.get_double("compaction friction");
    compaction_damping   = prm.get_double("compaction local damping");
    loading_damping      = prm.get_double("loading local damping");
    friction_factor = prm.get("friction factor");
    friction_factor_at = nullptr;
    if (dealii::Utilities::trim(friction_factor) != "1")
      {
        const auto f       = position_function("Material/DEM RVE/friction factor", friction_factor);
        friction_factor_at = [f](const std::array<double, 3> &x) { return f->value(dealii::Point<3>(x[0], x[1], x[2])); };
      }
    const std::string apart = prm.get("when the packing comes apart");
    apart_rule = apart == "stress free" ? ApartRule::stress_free : apart == "relaxed stress" ? ApartRule::relaxed_stress
                                                                                           : ApartRule::cut_back;
    const std::string law = prm.get("contact law");
    prm.enter_subsection("Contact law");
    contact_law = micro::parse_contact_law(prm, law);
    prm.leave_subsection();
    integration.parse(prm);
    rve.loading_steps           = prm.get_integer("loading steps");
    rve.loading_strain_rate     = prm.get_double("loading strain rate");
    rve.loading_inertial_number = prm.get_double("loading inertial number");
    rve.exponential_map         = prm.get("cell deformation") == "exp(strain)";
    rve.continue_trials         = prm.get("trial start") == "last trial";
    rve.network_predictor       = prm.get("trial predictor") == "relaxed network";
    rve.unbalanced_tolerance    = prm.get_double("unbalanced force tolerance");
    rve.kinetic_ratio_tolerance = prm.get_double("kinetic energy ratio tolerance");
    rve.max_relaxation_steps    = prm.get_integer("maximum relaxation steps");
    const std::string tangent = prm.get("tangent");
    pool.strategy = tangent == "full newton"       ? TangentStrategy::full_newton
                    : tangent == "modified newton" ? TangentStrategy::modified_newton
                    : tangent == "affine"          ? TangentStrategy::affine
                                                   : TangentStrategy::relaxed;
    pool.scheme     = prm.get("finite differences") == "forward" ? FiniteDifference::forward : FiniteDifference::central;
    pool.probe_size = prm.get_double("probe size");
    pool.rebalance_every = prm.get_integer("rebalance every");
    pool.tangent_floor   = prm.get_double("tangent eigenvalue floor");
    pool.excited_fraction = prm.get_double("probe excitation threshold");
    pool.skip_quiet_points = prm.get_bool("skip quiet points");
    pool.quiet_margin      = prm.get_double("quiet point margin");
    pool.quiet_tolerance   = prm.get_double("quiet point tolerance");
    base::require(r_max >= r_min && r_min > 0, "Material/DEM RVE/maximum radius", r_max, ">= the minimum radius > 0");
    base::require(preparation_pressure > 0, "Material/DEM RVE/preparation pressure", preparation_pressure, "> 0 Pa");
    base::require(pool.probe_size > 0 && pool.probe_size < 0.01, "Material/DEM RVE/probe size", pool.probe_size, "in (0, 0.01)");
    if (packing == "file" && packing_file.empty())
      throw base::InputError("Material/DEM RVE/packing file: a file is needed for packing = file");
    rve.validate();
  }

  template <int dim>
  std::unique_ptr<MaterialEvaluator<dim>> MaterialParameters::create(MPI_Comm comm, PointStates states) const
  {
    try
      {
        for (const auto &m : material_models)
          if (model == m.name)
            {
              if constexpr (dim == 2)
                return m.create_2d(*this, comm, states);
              else
                return m.create_3d(*this, comm, states);
            }
      }
    catch (const base::InputError &e)
      {
        const std::string what = e.what();
        throw base::InputError(what.rfind("Material", 0) == 0 ? what : "Material (" + model + "): " + what);
      }
    throw base::InputError("Material/model: unknown model '" + model + "'");
  }

  template std::unique_ptr<MaterialEvaluator<2>> MaterialParameters::create<2>(MPI_Comm, PointStates) const;
  template std::unique_ptr<MaterialEvaluator<3>> MaterialParameters::create<3>(MPI_Comm, PointStates) const;
} // namespace fe2dem::coupling
