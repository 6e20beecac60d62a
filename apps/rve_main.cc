// fe2dem-rve case.prm: one periodic DEM RVE test for constitutive studies (prepare a packing, then run a
// loading program), writing a CSV time series and the parameters used into the output folder.
//   fe2dem-rve --print-parameters   lists every parameter with its documentation and default.
// Exit codes: 0 done, 1 bad input (named), 2 usage, 3 a target not reached (an unconverged preparation,
// a program stopped by its step cap or ending off its stress targets; the output so far is written).
#include <fe2dem/micro/loading_program.h>
#include <fe2dem/micro/mixed_loading.h>
#include <fe2dem/micro/network_tangent.h>
#include <fe2dem/micro/output.h>
#include <fe2dem/micro/particle_output.h>
#include <fe2dem/micro/strain_path.h>
#include <fe2dem/micro/packing.h>
#include <fe2dem/micro/packing_file.h>
#include <fe2dem/micro/rve.h>
#include "required_entries.h"
#include <fe2dem/coupling/dem_rve_material.h>
#include <fe2dem/coupling/point_pool.h>
#include <fe2dem/coupling/checkpoint.h>

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/utilities.h>

#include <unsupported/Eigen/MatrixFunctions>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

using namespace fe2dem::micro;
using fe2dem::base::round_trip;
using dealii::ParameterHandler;
namespace Patterns = dealii::Patterns;

namespace
{
  struct RunParameters
  {
    int         dimension = 2;
    unsigned    n_particles = 400;
    double      r_min = 0.9e-3, r_max = 1.1e-3, gas_fraction = 0.3;
    RadiusDistribution radii;
    unsigned    seed = 1;
    std::string packing_file, law = "linear";
    std::string checkpoint; ///< start from this FE2 material point's committed state instead
    fe2dem::coupling::MaterialPointId material_point;
    double      target_pressure = 1e5, compaction_friction = 0.0, compaction_damping = 0.2, loading_damping = 0.1;
    double      stress_tolerance = 0.1;
    unsigned long preparation_steps = 200000;
    std::string     program = "triaxial";
    LoadingSettings loading;
    std::vector<double> strain_tensor;
    unsigned            increments = 10;
    std::string         strain_path_file;
    std::string         deformation_path_file; ///< deformation path: rows of F
    std::vector<double> velocity_gradient;     ///< velocity gradient: L, 1/s, row by row
    double              duration = 1e-3;       ///< velocity gradient: s
    double              rotation_angle = 40;   ///< rotation: degrees
    std::vector<double> rotation_axis;         ///< rotation: 3D axis
    unsigned            particle_files_every = 0;
    RveParameters       rve_parameters;
    std::string output = "output/rve";
    unsigned    every  = 200;
    std::string tangents = "network"; ///< strain path: what tangent.csv gets per increment
    double      tangent_probe_size = 1e-4;

    static void declare(ParameterHandler &prm)
    {
      prm.enter_subsection("Packing");
      prm.declare_entry("dimension", "2", Patterns::Integer(2, 3), "2 (disks) or 3 (spheres)", true);
      prm.declare_entry("number of particles", "400", Patterns::Integer(2), "Particles of the generated gas");
      prm.declare_entry("minimum radius", "0.9e-3", Patterns::Double(0), "m; radii uniform in [min, max]");
      prm.declare_entry("maximum radius", "1.1e-3", Patterns::Double(0), "m");
      prm.declare_entry("radius distribution", "uniform", Patterns::Selection("uniform|lognormal|list"),
                        "uniform in [min, max]; lognormal truncated to [min, max]; list: the radii below, repeated");
      prm.declare_entry("lognormal median", "1e-3", Patterns::Double(0), "m, median radius of the lognormal");
      prm.declare_entry("lognormal sigma", "0.1", Patterns::Double(0), "standard deviation of ln(r)");
      prm.declare_entry("radius list", "", Patterns::List(Patterns::Double(0), 0), "m, comma-separated radii");
      prm.declare_entry("gas packing fraction", "0.3", Patterns::Double(0, 0.5), "Packing fraction of the gas");
      prm.declare_entry("seed", "1", Patterns::Integer(0), "Random seed of the gas (reproducible)");
      prm.declare_entry("file", "", Patterns::Anything(),
                        "Start from this packing file instead of a gas (format: micro/include/fe2dem/micro/packing_file.h)");
      prm.declare_entry("checkpoint", "", Patterns::Anything(),
                        "Start from the committed RVE of one material point of an fe2dem checkpoint (HDF5) instead: "
                        "its particles, contact histories, cell and reference cell, contact law and integration "
                        "parameters (Contact law, Integration and Preparation are not used); strains stay relative "
                        "to its prepared cell, as in the FE2 run");
      prm.declare_entry("material point", "0, 0", Patterns::List(Patterns::Integer(0), 2, 2),
                        "checkpoint: the point as fe2dem names it in its messages: cell, q");
      prm.leave_subsection();
      prm.enter_subsection("Contact law");
      prm.declare_entry("law", "linear", Patterns::Selection(contact_law_names()), "Contact law", true);
      declare_contact_laws(prm);
      prm.leave_subsection();
      IntegrationParameters::declare(prm);
      prm.enter_subsection("Preparation");
      prm.declare_entry("target pressure", "1e5", Patterns::Double(0), "Pa; isotropic compaction by servo");
      prm.declare_entry("compaction friction", "0", Patterns::Double(0),
                        "Friction during compaction (0 gives dense packings); the law's friction applies afterwards");
      prm.declare_entry("compaction local damping", "0.2", Patterns::Double(0, 0.99), "Cundall damping during compaction");
      prm.declare_entry("maximum steps", "200000", Patterns::Integer(1),
                        "Step cap of the compaction (exit 3 when it ends there unconverged)");
      prm.leave_subsection();
      prm.enter_subsection("Loading");
      prm.declare_entry("program", "triaxial", Patterns::Selection(loading_program_names()),
                        loading_program_descriptions() + " (micro/loading_program.h)", true);
      prm.declare_entry("target strain tensor", "-0.01, 0, 0, 0.005", Patterns::List(Patterns::Double(), 4, 9),
                        "strain path: components row by row (dim x dim values, symmetric part used)");
      prm.declare_entry("increments", "10", Patterns::Integer(1), "strain path: number of increments");
      prm.declare_entry("strain path file", "", Patterns::Anything(),
                        "strain path: a table with one row per increment, the dim x dim total strain components row "
                        "by row (commas or blanks, '#' comments, an optional header line); when set, it replaces "
                        "'target strain tensor' and 'increments'");
      prm.declare_entry("deformation path file", "", Patterns::Anything(),
                        "deformation path: a table in the layout of the strain path file whose rows are full "
                        "deformation gradients F (H = F H0, not symmetrised), det F > 0");
      prm.declare_entry("velocity gradient", "0, -1, 1, 0", Patterns::List(Patterns::Double(), 4, 9),
                        "velocity gradient: L in 1/s, row by row, held for 'duration' (F = exp(L t))");
      prm.declare_entry("duration", "1e-3", Patterns::Double(0), "velocity gradient: s, > 0");
      prm.declare_entry("rotation angle", "40", Patterns::Double(), "rotation: degrees, |angle| < 180 per increment");
      prm.declare_entry("rotation axis", "0, 0, 1", Patterns::List(Patterns::Double(), 3, 3),
                        "rotation: the axis (3D; in 2D the rotation is in the plane)");
      prm.declare_entry("steps per increment", "2000", Patterns::Integer(1), "strain path: DEM steps per increment");
      prm.declare_entry("cell deformation", "I + strain", Patterns::Selection("I + strain|exp(strain)"),
                        "strain path: the cell is driven to F = I + eps, or to exp(eps) (det F = exp(tr eps)); "
                        "rve.csv reports sym(F) - I, or log(sym F)");
      prm.declare_entry("unbalanced force tolerance", "0.01", Patterns::Double(0),
                        "strain path: relaxation ends below this unbalanced-force ratio ...");
      prm.declare_entry("kinetic energy ratio tolerance", "1e-4", Patterns::Double(0), "... and kinetic/elastic below this");
      prm.declare_entry("maximum relaxation steps", "20000", Patterns::Integer(0), "strain path: relaxation cap per increment");
      prm.declare_entry("confining pressure", "1e5", Patterns::Double(0), "Pa");
      prm.declare_entry("free shear", "false", Patterns::Bool(),
                        "triaxial: hold the shear stresses at zero (smooth platens: the path of a homogeneous FE2 "
                        "element) instead of the shear strains");
      prm.declare_entry("strain rate", "1", Patterns::Double(0), "1/s: axial compression rate or shear rate");
      prm.declare_entry("target strain", "0.1", Patterns::Double(0), "Axial strain or shear strain gamma at the end");
      prm.declare_entry("local damping", "0.1", Patterns::Double(0, 0.99), "Cundall damping during loading");
      prm.declare_entry("maximum steps", "1000000", Patterns::Integer(1), "Step cap of the loading program");
      prm.declare_entry("stress tolerance", "0.1", Patterns::Double(0),
                        "servo-driven programs: largest |sigma - target| at the end, relative to the largest target "
                        "stress, for a run to count as reaching its targets (exit 3 beyond)");
      prm.leave_subsection();
      prm.enter_subsection("Output");
      prm.declare_entry("folder", "output/rve", Patterns::Anything(), "Output folder (created)");
      prm.declare_entry("every", "200", Patterns::Integer(1), "Steps between CSV rows");
      prm.declare_entry("particle files every", "0", Patterns::Integer(0),
                        "ParaView snapshots (particles-NNNNN.vtu, periodic_cell-NNNNN.vtu, particles.pvd, "
                        "periodic_cell.pvd) every N steps, or every N increments of a strain path; 0: none");
      prm.declare_entry("tangents", "network", Patterns::Selection("none|network|network and probes"),
                        "strain path: tangent.csv gets at each committed increment the affine and the relaxed "
                        "tangent of the contact network (micro/network_tangent.h), and with probes the tangent of "
                        "central differences of relaxed answers (tangent probe size)");
      prm.declare_entry("tangent probe size", "1e-4", Patterns::Double(0), "strain h of those probes, (0, 0.01)");
      prm.leave_subsection();
    }

    void parse(ParameterHandler &prm)
    {
      prm.enter_subsection("Packing");
      dimension    = prm.get_integer("dimension");
      n_particles  = prm.get_integer("number of particles");
      r_min        = prm.get_double("minimum radius");
      r_max        = prm.get_double("maximum radius");
      const std::string kind = prm.get("radius distribution");
      radii.kind  = kind == "lognormal" ? RadiusDistribution::lognormal
                    : kind == "list"    ? RadiusDistribution::list
                                        : RadiusDistribution::uniform;
      radii.r_min = r_min, radii.r_max = r_max;
      radii.median = prm.get_double("lognormal median");
      radii.sigma  = prm.get_double("lognormal sigma");
      radii.values.clear();
      for (const auto &v : dealii::Utilities::split_string_list(prm.get("radius list")))
        radii.values.push_back(std::stod(v));
      gas_fraction = prm.get_double("gas packing fraction");
      seed         = prm.get_integer("seed");
      packing_file = prm.get("file");
      checkpoint   = prm.get("checkpoint");
      {
        const auto ids = dealii::Utilities::split_string_list(prm.get("material point"));
        material_point = {std::stoull(ids[0]), static_cast<std::uint32_t>(std::stoul(ids[1]))};
      }
      prm.leave_subsection();
      prm.enter_subsection("Contact law");
      law = prm.get("law");
      prm.leave_subsection();
      prm.enter_subsection("Preparation");
      target_pressure     = prm.get_double("target pressure");
      compaction_friction = prm.get_double("compaction friction");
      compaction_damping  = prm.get_double("compaction local damping");
      preparation_steps   = prm.get_integer("maximum steps");
      prm.leave_subsection();
      prm.enter_subsection("Loading");
      program         = prm.get("program");
      loading.confining_pressure = prm.get_double("confining pressure");
      loading.free_shear         = prm.get_bool("free shear");
      loading.strain_rate        = prm.get_double("strain rate");
      loading.target_strain      = prm.get_double("target strain");
      loading_damping            = prm.get_double("local damping");
      loading.max_steps          = prm.get_integer("maximum steps");
      stress_tolerance           = prm.get_double("stress tolerance");
      strain_tensor.clear();
      for (const auto &v : dealii::Utilities::split_string_list(prm.get("target strain tensor")))
        strain_tensor.push_back(std::stod(v));
      increments                                  = prm.get_integer("increments");
      strain_path_file                            = prm.get("strain path file");
      deformation_path_file                       = prm.get("deformation path file");
      velocity_gradient.clear();
      for (const auto &v : dealii::Utilities::split_string_list(prm.get("velocity gradient")))
        velocity_gradient.push_back(std::stod(v));
      duration       = prm.get_double("duration");
      rotation_angle = prm.get_double("rotation angle");
      rotation_axis.clear();
      for (const auto &v : dealii::Utilities::split_string_list(prm.get("rotation axis")))
        rotation_axis.push_back(std::stod(v));
      rve_parameters.loading_steps                = prm.get_integer("steps per increment");
      rve_parameters.exponential_map              = prm.get("cell deformation") == "exp(strain)";
      rve_parameters.unbalanced_tolerance         = prm.get_double("unbalanced force tolerance");
      rve_parameters.kinetic_ratio_tolerance      = prm.get_double("kinetic energy ratio tolerance");
      rve_parameters.max_relaxation_steps         = prm.get_integer("maximum relaxation steps");
      prm.leave_subsection();
      prm.enter_subsection("Output");
      output = prm.get("folder");
      every  = prm.get_integer("every");
      particle_files_every = prm.get_integer("particle files every");
      tangents             = prm.get("tangents");
      tangent_probe_size   = prm.get_double("tangent probe size");
      prm.leave_subsection();
      if (!packing_file.empty() && !checkpoint.empty())
        throw InputError("parameters 'file' and 'checkpoint' (subsection Packing) are both set: start from one of them");
      require(r_min > 0, "minimum radius", r_min, "> 0 m");
      require(r_max >= r_min, "maximum radius", r_max, ">= the minimum radius");
      require(target_pressure > 0, "target pressure", target_pressure, "> 0 Pa");
      // a central difference of h = 0 is 0/0 (issue 28: tangent.csv got nan), h >= 1 inverts the cell
      require(tangent_probe_size > 0 && tangent_probe_size < 0.01, "tangent probe size", tangent_probe_size, "in (0, 0.01)");
      with_loading_program(program, [&](auto chosen) {
        using Program = decltype(chosen);
        if (Program::strain_driven)
          {
            require(loading.strain_rate > 0, "strain rate", loading.strain_rate, "> 0 1/s for the " + program + " program");
            require(loading.target_strain > 0, "target strain", loading.target_strain,
                    "> 0 for the " + program + " program");
          }
        if (Program::confined)
          require(loading.confining_pressure > 0, "confining pressure", loading.confining_pressure,
                  "> 0 Pa for the " + program + " program");
      });
      if (program == "deformation path" && deformation_path_file.empty())
        throw InputError("parameter 'deformation path file' (subsection Loading) is needed for the deformation path program");
      if (program == "velocity gradient")
        require(duration > 0 && std::isfinite(duration), "duration", duration, "> 0 s for the velocity gradient program");
      if (program == "rotation")
        {
          require(std::abs(rotation_angle) / increments < 180, "rotation angle", rotation_angle,
                  "below 180 degrees per increment");
          require(Eigen::Vector3d(rotation_axis[0], rotation_axis[1], rotation_axis[2]).norm() > 0, "rotation axis",
                  0.0, "not zero");
        }
    }
  };

  template <class Law>
  typename Law::Parameters law_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Contact law");
    const auto p = std::get<typename Law::Parameters>(parse_contact_law(prm, Law::name));
    prm.leave_subsection();
    return p;
  }

  std::string format_time(double s)
  {
    char b[32];
    if (s < 60.0)
      std::snprintf(b, sizeof b, "%.1fs", s);
    else
      std::snprintf(b, sizeof b, "%dm%02ds", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
    return b;
  }

  /// Isotropic compaction of the gas to the preparation pressure, then the loading friction and damping;
  /// the compacted state is the reference of the strains.
  /// Returns the criteria an unconverged compaction missed ("" when it converged).
  template <int dim, class Law, class Elapsed>
  std::string prepare(const RunParameters &rp, DemSystem<dim, Law> &rve, typename Law::Parameters law, double loading_friction,
                      const Elapsed &elapsed)
  {
    std::printf("preparation: %zu particles, isotropic compaction to %.4g Pa ...\n", rve.n_particles(), rp.target_pressure);
    CompactionParameters cp;
    cp.target_pressure = rp.target_pressure;
    cp.max_steps       = rp.preparation_steps;
    const CompactionReport rep = compress_isotropic(rve, cp);
    rve.zero_velocities();
    const double e = 1.0 / rep.packing_fraction - 1.0;
    std::printf("  %lu steps (%s), %.1f s: p = %.4g Pa, packing fraction %.4f, void ratio %.4f, Z %.3f, Z_m %.3f, "
                "unbalanced %.2e, kinetic/elastic %.2e\n",
                rep.steps, rep.converged ? "converged" : "step cap reached", elapsed(), rep.pressure + 0.0,
                rep.packing_fraction, e, rep.coordination, rve.diagnostics().mechanical_coordination, rep.unbalanced,
                rep.kinetic_ratio);
    write_packing(rp.output + "/prepared_packing.txt", Packing<dim>{PeriodicCell<dim>(rve.cell().matrix()),
                                                                   rve.particles().x, rve.particles().radius});
    law.friction = loading_friction;
    rve.set_law_parameters(law);
    rve.set_local_damping(rp.loading_damping);
    rve.cell().reset_reference(rve.cell().matrix());
    rve.reset_energy_balance();
    if (rep.converged)
      return "";
    char        buf[160];
    std::string missed;
    if (std::abs(rep.pressure - cp.target_pressure) > cp.pressure_tolerance * cp.target_pressure)
      std::snprintf(buf, sizeof buf, "p = %.4g Pa, not the target (raise the number of particles, the gas packing "
                    "fraction or Preparation/maximum steps)", rep.pressure + 0.0), missed += buf;
    if (rep.unbalanced > cp.unbalanced_tolerance)
      std::snprintf(buf, sizeof buf, "%sunbalanced force ratio %.3g above %g", missed.empty() ? "" : "; ", rep.unbalanced,
                    cp.unbalanced_tolerance), missed += buf;
    if (!(rep.kinetic_ratio <= cp.kinetic_ratio_tolerance))
      std::snprintf(buf, sizeof buf, "%skinetic/elastic energy %.3g above %g (particles still moving; in a very stiff "
                    "packing the rattlers, against a tiny elastic energy)", missed.empty() ? "" : "; ",
                    rep.kinetic_ratio, cp.kinetic_ratio_tolerance), missed += buf;
    return missed.empty() ? "the unbalanced torque ratio above its tolerance" : missed;
  }

  /// The committed RVE of one FE2 material point, with everything it carries (contact histories, its
  /// reference cell, law and integration parameters, energy bookkeeping): continuing it here is what the
  /// FE2 run would compute for the same strains.
  template <int dim, class Law>
  void start_from_checkpoint(const RunParameters &rp, DemSystem<dim, Law> &rve)
  {
    const auto point = fe2dem::coupling::read_point_state(rp.checkpoint, rp.material_point);
    const std::string where = "material point (cell " + std::to_string(rp.material_point.cell) + ", q " +
                              std::to_string(rp.material_point.q) + ") of " + rp.checkpoint;
    if (point.dimension != dim)
      throw InputError("parameter 'dimension' = " + std::to_string(dim) + ": the checkpoint " + rp.checkpoint +
                       " is of a " + std::to_string(point.dimension) + "D run");
    const std::string material = "dem rve (" + rp.law + ")";
    if (point.material != material)
      throw InputError("parameter 'law' = " + rp.law + ": the checkpoint " + rp.checkpoint + " holds the material '" +
                       point.material + "', not '" + material + "'");
    using Pool = fe2dem::coupling::PointPool<dim, fe2dem::coupling::DemPoint<dim, Law>>;
    fe2dem::coupling::Tensor2<dim> committed_stress;
    fe2dem::coupling::load_point_bytes(Pool::point_bytes(point.bytes, &committed_stress), rve);
    rve.compute_forces();
    const auto d = rve.diagnostics();
    double difference = 0, scale = 0; // the pool stores the symmetric part of the committed stress
    const auto stress = fe2dem::coupling::symmetric_part<dim>(d.stress);
    for (int ab = 0; ab < dim * dim; ++ab)
      {
        difference = std::max(difference, std::abs(stress[ab] - committed_stress[ab]));
        scale      = std::max(scale, std::abs(committed_stress[ab]));
      }
    if (!(difference <= 1e-9 * scale))
      throw InputError("the RVE state of " + where +
                       " does not give the stress it was committed with (corrupt, or from another build?)");
    const Mat<dim> eps = strain_of<dim>(rve.cell().deformation(), rp.rve_parameters.exponential_map);
    std::string strain;
    for (int a = 0; a < dim; ++a)
      for (int b = a; b < dim; ++b)
        {
          char buf[64];
          std::snprintf(buf, sizeof buf, " eps_%c%c %.6g", "xyz"[a], "xyz"[b], eps(a, b));
          strain += buf;
        }
    std::printf("start: the committed RVE of %s (step %u, t = %.6g): %zu particles, p = %.4g Pa, packing fraction "
                "%.4f, Z %.3f, Z_m %.3f, %zu particles in the network, strain%s; its contact law and integration parameters (Contact law, "
                "Integration and Preparation are not used)\n",
                where.c_str(), point.step, point.time, rve.n_particles(), d.pressure, d.packing_fraction,
                d.coordination, d.mechanical_coordination, d.n_network, strain.c_str());
  }

  /// Exit code 3 of fe2dem-rve: the run went to its end, but a target was not reached (said on stderr).
  int target_missed(const std::string &what)
  {
    std::fprintf(stderr, "fe2dem-rve: %s\n", what.c_str());
    return 3;
  }

  template <int dim, class Law>
  int run(const RunParameters &rp, ParameterHandler &prm)
  {
    const auto start = std::chrono::steady_clock::now();
    auto elapsed     = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    IntegrationParameters ip;
    ip.parse(prm);
    typename Law::Parameters law = law_parameters<Law>(prm);
    const double             loading_friction = law.friction;
    create_directories(rp.output);
    {
      std::ostringstream echo;
      prm.print_parameters(echo, ParameterHandler::PRM);
      write_file_atomically(rp.output + "/parameters.prm", echo.str());
    }

    Packing<dim> packing =
      !rp.packing_file.empty() ? read_packing<dim>(rp.packing_file)
      : rp.checkpoint.empty()  ? lattice_gas<dim>(draw_radii(rp.n_particles, rp.radii, rp.seed), rp.gas_fraction, rp.seed + 1, ip.thickness)
                               : lattice_gas<dim>(std::vector<double>(2, rp.r_max), rp.gas_fraction, 1, ip.thickness); // overwritten
    law.friction = rp.compaction_friction;
    ip.local_damping = rp.compaction_damping;
    DemSystem<dim, Law> rve(packing.cell, packing.x, packing.radius, law, ip);
    if (!rp.checkpoint.empty())
      start_from_checkpoint(rp, rve);
    else if (const std::string missed = prepare(rp, rve, law, loading_friction, elapsed); !missed.empty())
      return target_missed("the preparation did not converge within Preparation/maximum steps = " +
                           std::to_string(rp.preparation_steps) + ": " + missed + " (the state reached is in " +
                           rp.output + "/prepared_packing.txt)");

    std::ostringstream csv;
    bool full_deformation = false; // the programs of full deformation gradients: Hencky strain, rotation
    with_loading_program(rp.program, [&](auto chosen) {
      full_deformation = drives_deformation_gradient<decltype(chosen)>::value;
    });
    csv << "# fe2dem-rve " << rp.program << ", " << dim << "D; stress tension positive (Pa), strain = "
        << (full_deformation                  ? "log V = log(F F^T)/2 (Hencky, Eulerian)"
            : rp.rve_parameters.exponential_map ? "log(sym F)"
                                                : "sym(F) - I")
        << "; rotation = R of F = R U (" << (dim == 2 ? "angle, rad" : "rotation vector: axis times angle, rad") << ");\n"
        << "# p = -tr(sigma)/" << dim << ", q = " << (dim == 3 ? "sqrt(3/2 s:s)" : "sqrt(2 s:s)")
        << ", ev = tr(strain) (positive in dilation; small-strain), volume_ratio = det F = V/V0 (any strain)\nstep,time";
    for (int a = 0; a < dim; ++a)
      for (int b = a; b < dim; ++b)
        csv << ",eps_" << "xyz"[a] << "xyz"[b];
    for (int a = 0; a < dim; ++a)
      for (int b = a; b < dim; ++b)
        csv << ",sigma_" << "xyz"[a] << "xyz"[b];
    csv << ",p,q,ev,Z,Zm,packing_fraction,unbalanced,kinetic_energy,kinetic_to_elastic,inertial_number,"
           "sliding_fraction,volume_ratio,unbalanced_torque"
        << (dim == 2 ? ",rotation\n" : ",rotation_x,rotation_y,rotation_z\n");
    double d_mean = 0.0; // mean diameter, for the inertial number
    for (double r : rve.particles().radius)
      d_mean += 2.0 * r / rve.n_particles();
    auto row = [&](unsigned long step) {
      const auto     d = rve.diagnostics();
      const Mat<dim> F   = rve.cell().deformation();
      const Mat<dim> eps = full_deformation ? hencky_strain<dim>(F) : strain_of<dim>(F, rp.rve_parameters.exponential_map);
      std::vector<double> values{rve.time()}; // the columns after step, in the header's order
      for (int a = 0; a < dim; ++a)
        for (int b = a; b < dim; ++b)
          values.push_back(eps(a, b));
      for (int a = 0; a < dim; ++a)
        for (int b = a; b < dim; ++b)
          values.push_back(0.5 * (d.stress(a, b) + d.stress(b, a)));
      // inertial number I = gamma_dot d sqrt(rho / p) (GDR MiDi, Eur. Phys. J. E 14 (2004) 341), with
      // gamma_dot = sqrt(2 D':D') the deviatoric strain rate of the cell
      const Mat<dim> D     = 0.5 * (rve.velocity_gradient() + rve.velocity_gradient().transpose());
      const Mat<dim> D_dev = D - D.trace() / dim * Mat<dim>::Identity();
      const double   rate  = std::sqrt(2.0 * D_dev.cwiseProduct(D_dev).sum());
      const double   inertial =
        d.pressure > 0 ? rate * d_mean * std::sqrt(rve.integration_parameters().density / d.pressure) : 0.0;
      const double elastic = rve.elastic_energy();
      values.insert(values.end(),
                    {d.pressure, deviatoric_q<dim>(d.stress), eps.trace(), d.coordination, d.mechanical_coordination,
                     d.packing_fraction, d.unbalanced_force_ratio, d.kinetic_energy,
                     elastic > 0 ? d.kinetic_energy / elastic : 0.0, inertial,
                     d.n_contacts ? double(d.n_sliding) / d.n_contacts : 0.0, rve.cell().deformation().determinant(),
                     d.unbalanced_torque_ratio});
      const Mat<dim> R = polar_rotation<dim>(F);
      if constexpr (dim == 2)
        values.push_back(std::atan2(R(1, 0), R(0, 0)));
      else
        {
          const Eigen::AngleAxisd turn(R);
          for (int a = 0; a < 3; ++a)
            values.push_back(turn.angle() * turn.axis()[a] + 0.0);
        }
      // no non-finite number is written as a result (issue 28, 2): the run stops, rve.csv ends before it
      for (std::size_t k = 0; k < values.size(); ++k)
        if (!std::isfinite(values[k]))
          {
            write_file_atomically(rp.output + "/rve.csv", csv.str());
            throw SimulationError("step " + std::to_string(step) + ": rve.csv column " + std::to_string(k + 2) + " = " +
                                  std::to_string(values[k]) +
                                  " is not finite (the run is stopped; rve.csv ends at the step before)");
          }
      csv << step; // every number in the fewest digits that read back to it
      for (const double v : values)
        csv << ',' << round_trip(v);
      csv << '\n';
      return d;
    };

    std::vector<std::pair<double, std::string>> particle_series, cell_series;
    auto snapshot = [&](unsigned long index) {
      char name[64];
      std::snprintf(name, sizeof name, "%05lu.vtu", index);
      write_file_atomically(rp.output + "/particles-" + name, particles_vtu<dim>(rve.particles(), rve.velocity_gradient()));
      write_file_atomically(rp.output + "/periodic_cell-" + name, periodic_cell_vtu<dim>(rve.cell().matrix()));
      particle_series.emplace_back(rve.time(), std::string("particles-") + name);
      cell_series.emplace_back(rve.time(), std::string("periodic_cell-") + name);
      write_file_atomically(rp.output + "/particles.pvd", pvd_collection(particle_series));
      write_file_atomically(rp.output + "/periodic_cell.pvd", pvd_collection(cell_series));
    };

    const double   dt = rve.time_step();
    const Mat<dim> H0 = rve.cell().matrix();
    unsigned long  n_steps = 0, program_steps = 0;
    StepDrive<dim, Law> drive;
    bool                increments = false;
    MixedLoading<dim>   control; // its stress targets are checked at the end
    with_loading_program(rp.program, [&](auto chosen) {
      using Program = decltype(chosen);
      program_steps = Program::n_steps(rp.loading, dt);
      n_steps       = std::min(program_steps, rp.loading.max_steps);
      drive         = Program::template drive<dim, Law>(rp.loading, H0);
      increments    = Program::increments;
      control       = stress_control<Program, dim>(rp.loading);
    });
    if (increments) // the strain path
      {
        std::vector<Mat<dim>> targets; // strains, or deformation gradients F for the programs of F
        auto values_of = [&](const std::vector<double> &v, const char *name) {
          if (v.size() != dim * dim)
            throw InputError("parameter '" + std::string(name) + "' needs " + std::to_string(dim * dim) + " values for a " +
                             std::to_string(dim) + "D run, found " + std::to_string(v.size()));
          Mat<dim> m;
          for (int a = 0; a < dim; ++a)
            for (int b = 0; b < dim; ++b)
              m(a, b) = v[a * dim + b];
          return m;
        };
        if (rp.program == "deformation path")
          targets = read_deformation_path_file<dim>(rp.deformation_path_file);
        else if (rp.program == "velocity gradient") // F = exp(L t) (dF/dt = L F)
          {
            const Mat<dim> L = values_of(rp.velocity_gradient, "velocity gradient");
            for (unsigned k = 1; k <= rp.increments; ++k)
              targets.push_back(Mat<dim>(L * (rp.duration * k / rp.increments)).exp());
          }
        else if (rp.program == "rotation") // F = exp(theta [axis]x), Rodrigues' rotation
          {
            Mat<dim> W = Mat<dim>::Zero();
            if constexpr (dim == 2)
              W << 0, -1, 1, 0;
            else
              {
                const Vec<3> a = Vec<3>(rp.rotation_axis[0], rp.rotation_axis[1], rp.rotation_axis[2]).normalized();
                W << 0, -a[2], a[1], a[2], 0, -a[0], -a[1], a[0], 0;
              }
            for (unsigned k = 1; k <= rp.increments; ++k)
              targets.push_back(Mat<dim>(W * (rp.rotation_angle * M_PI / 180.0 * k / rp.increments)).exp());
          }
        else if (!rp.strain_path_file.empty())
          targets = read_strain_path_file<dim>(rp.strain_path_file);
        else
          {
            if (rp.strain_tensor.size() != dim * dim)
              throw InputError("parameter 'target strain tensor' needs " + std::to_string(dim * dim) + " values for a " +
                               std::to_string(dim) + "D run, found " + std::to_string(rp.strain_tensor.size()));
            Mat<dim> target;
            for (int a = 0; a < dim; ++a)
              for (int b = 0; b < dim; ++b)
                target(a, b) = rp.strain_tensor[a * dim + b];
            for (unsigned k = 1; k <= rp.increments; ++k)
              targets.push_back((static_cast<double>(k) / rp.increments) * target);
          }
        const unsigned n_increments = targets.size();
        Rve<dim, Law>  driver(rve, rp.rve_parameters);
        // tangent.csv: Mandel notation (Mandel 1965; Nagel et al., Comput. Mech. 59 (2017) 1087), the symmetric
        // stress and strain as vectors with sqrt(2) on the shear components, so that C_M is the matrix of
        // d sigma = C : d eps; m_IJ is row I (stress) column J (strain), round-trip precision
        const std::vector<std::pair<int, int>> pairs =
          dim == 2 ? std::vector<std::pair<int, int>>{{0, 0}, {1, 1}, {0, 1}}
                   : std::vector<std::pair<int, int>>{{0, 0}, {1, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}};
        std::ostringstream tangent_csv;
        tangent_csv << "# fe2dem-rve strain path: tangents d sigma / d eps at each committed increment, Mandel "
                       "notation, order ";
        for (const auto &[a, b] : pairs)
          tangent_csv << "xyz"[a] << "xyz"[b] << ' ';
        tangent_csv << "(sqrt(2) on shear); Pa; affine: the contacts' stiffness with affine motion (paper eq. 33); "
                       "relaxed: with the particles in equilibrium (eq. 42); probed: central differences of relaxed "
                       "answers, h = "
                    << rp.tangent_probe_size << "\nincrement,tangent";
        for (std::size_t I = 0; I < pairs.size(); ++I)
          for (std::size_t J = 0; J < pairs.size(); ++J)
            tangent_csv << ",m_" << I + 1 << J + 1;
        tangent_csv << '\n';
        auto mandel_row = [&](unsigned k, const char *kind, const std::array<double, dim * dim * dim * dim> &C) {
          for (const double c : C) // never written as a result (issue 28, 2)
            if (!std::isfinite(c))
              throw SimulationError("increment " + std::to_string(k) + ": the " + kind +
                                    " tangent is not finite (tangent.csv ends at the increment before)");
          tangent_csv << k << ',' << kind;
          for (const auto &[a, b] : pairs)
            for (const auto &[c, d] : pairs)
              {
                const double w = (a == b ? 1.0 : std::sqrt(2.0)) * (c == d ? 1.0 : std::sqrt(2.0));
                char         buf[40];
                std::snprintf(buf, sizeof buf, ",%.17g", w * C[((a * dim + b) * dim + c) * dim + d]);
                tangent_csv << buf;
              }
          tangent_csv << '\n';
        };
        auto write_tangents = [&](unsigned k) {
          if (rp.tangents == "none")
            return;
          DemSystem<dim, Law> state = driver.committed();
          mandel_row(k, "affine", state.affine_stiffness());
          const auto network = network_tangent(state);
          // the cell goes to F = I + eps (exp(eps): the same to first order, F = I taken); the programs of F
          // are probed by spatial strains, F -> (I + e) F
          if (network.ok)
            mandel_row(k, "relaxed",
                       strain_tangent<dim>(network.relaxed, rp.rve_parameters.exponential_map || full_deformation
                                                              ? Mat<dim>::Identity()
                                                              : state.cell().deformation()));
          else
            std::printf("  increment %u: no relaxed tangent (%s)\n", k, network.failure.c_str());
          if (rp.tangents != "network and probes")
            return;
          std::array<double, dim * dim * dim * dim> C{};
          const double h = rp.tangent_probe_size;
          for (const auto &[c, d] : pairs)
            {
              Mat<dim> e = Mat<dim>::Zero();
              e(c, d) = e(d, c) = h;
              const Mat<dim> strain = k == 0 ? Mat<dim>(Mat<dim>::Zero()) : targets[k - 1];
              const Mat<dim> F_k    = k == 0 ? Mat<dim>(Mat<dim>::Identity()) : targets[k - 1];
              const Mat<dim> I      = Mat<dim>::Identity();
              const auto     plus   = full_deformation ? driver.probe_deformation((I + e) * F_k) : driver.probe(strain + e);
              const auto     minus  = full_deformation ? driver.probe_deformation((I - e) * F_k) : driver.probe(strain - e);
              if (plus.status == RveStatus::failed || minus.status == RveStatus::failed)
                {
                  std::printf("  increment %u: a tangent probe failed (%s)\n", k,
                              (plus.status == RveStatus::failed ? plus : minus).message.c_str());
                  return;
                }
              // e has c d and d c: the difference is (C_abcd + C_abdc) h
              for (int a = 0; a < dim; ++a)
                for (int b = 0; b < dim; ++b)
                  {
                    const double v = 0.25 * ((plus.stress(a, b) + plus.stress(b, a)) - (minus.stress(a, b) + minus.stress(b, a))) /
                                     h / (c == d ? 1.0 : 2.0);
                    C[((a * dim + b) * dim + c) * dim + d] = C[((a * dim + b) * dim + d) * dim + c] = v;
                  }
            }
          mandel_row(k, "probed", C);
        };
        driver.restore_committed(rve); // its reference cell: total strains, as the FE2 run drives it
        rve.compute_forces();
        row(0);
        write_tangents(0);
        if (rp.particle_files_every)
          snapshot(0);
        unsigned long total = 0, apart = 0, unrelaxed = 0;
        const std::string table = full_deformation ? rp.deformation_path_file : rp.strain_path_file;
        std::printf("loading: %s in %u increments%s ...\n", rp.program.c_str(), n_increments,
                    table.empty() || (full_deformation && rp.program != "deformation path") ? "" : (" from " + table).c_str());
        for (unsigned k = 1; k <= n_increments; ++k)
          {
            const auto response =
              full_deformation ? driver.apply_deformation(targets[k - 1]) : driver.apply_strain(targets[k - 1]);
            if (response.status == RveStatus::failed)
              throw SimulationError("increment " + std::to_string(k) + ": " + response.message);
            driver.commit();
            rve = driver.committed();
            total += response.steps;
            row(total);
            write_tangents(k);
            if (rp.particle_files_every && (k % rp.particle_files_every == 0 || k == n_increments))
              snapshot(k);
            // the coupling reports such an RVE as failed (coupling/src/dem_rve_material.cc); here the path goes on
            const bool came_apart_now = came_apart<dim>(response.diagnostics);
            apart += came_apart_now;
            unrelaxed += response.status != RveStatus::converged;
            std::printf("  increment %u/%u: %lu DEM steps, %s, p %.4g Pa, q %.4g Pa%s\n", k, n_increments,
                        response.steps, response.status == RveStatus::converged ? "quasi-static" : response.message.c_str(),
                        response.diagnostics.pressure + 0.0, deviatoric_q<dim>(response.stress) + 0.0,
                        came_apart_now ? ", came apart (no contacts, or mechanical coordination below d + 1: an FE2 step would be cut back)"
                                       : "");
            write_file_atomically(rp.output + "/rve.csv", csv.str());
            if (rp.tangents != "none")
              write_file_atomically(rp.output + "/tangent.csv", tangent_csv.str());
          }
        if (apart > 0)
          std::printf("%lu of %u increments ended with the packing come apart\n", apart, n_increments);
        std::printf("done in %s: %s/rve.csv%s\n", format_time(elapsed()).c_str(), rp.output.c_str(),
                    rp.tangents == "none" ? "" : (", " + rp.output + "/tangent.csv").c_str());
        if (unrelaxed > 0) // its stresses are not answers at rest (issue 28, 7)
          return target_missed(std::to_string(unrelaxed) + " of " + std::to_string(n_increments) +
                               " increments were not relaxed to the quasi-static criteria within 'maximum relaxation "
                               "steps' = " + std::to_string(rp.rve_parameters.max_relaxation_steps));
        return 0;
      }
    std::printf("loading: %s, %lu steps of %.3g s ...\n", rp.program.c_str(), n_steps, dt);
    rve.compute_forces();
    row(0);
    if (rp.particle_files_every)
      snapshot(0);
    const double loading_start = elapsed();
    for (unsigned long k = 1; k <= n_steps; ++k)
      {
        rve.advance(drive(rve, k));
        if (rp.particle_files_every && (k % rp.particle_files_every == 0 || k == n_steps))
          {
            rve.compute_forces();
            snapshot(k);
          }
        if (k % rp.every == 0 || k == n_steps)
          {
            rve.compute_forces();
            const auto d = row(k);
            if (k % (rp.every * 25) == 0 || k == n_steps)
              {
                const double spent = elapsed() - loading_start;
                std::printf("  step %lu/%lu  |strain| %.4f  p %.4g Pa  q %.4g Pa  Z %.2f  unbalanced %.2e  %s, about %s left\n",
                            k, n_steps, rve.cell().small_strain().norm(), d.pressure, deviatoric_q<dim>(d.stress),
                            d.coordination, d.unbalanced_force_ratio, format_time(elapsed()).c_str(),
                            format_time(spent / k * (n_steps - k)).c_str());
                write_file_atomically(rp.output + "/rve.csv", csv.str()); // progress is never lost
              }
          }
      }
    write_file_atomically(rp.output + "/rve.csv", csv.str());
    std::printf("done in %s: %s/rve.csv, %s/parameters.prm%s\n", format_time(elapsed()).c_str(), rp.output.c_str(),
                rp.output.c_str(), rp.checkpoint.empty() ? (", " + rp.output + "/prepared_packing.txt").c_str() : "");
    if (n_steps < program_steps)
      return target_missed("the " + rp.program + " program was stopped by 'maximum steps' = " +
                           std::to_string(rp.loading.max_steps) + " after " + std::to_string(n_steps) + " of its " +
                           std::to_string(program_steps) + " steps: its target was not reached");
    rve.compute_forces();
    const double miss = stress_target_miss<dim>(control, rve.stress());
    char         percent[32];
    std::snprintf(percent, sizeof percent, "%.3g %%", 100 * miss);
    if (miss > 0)
      std::printf("the stress targets of the %s program are missed by %s at the end\n", rp.program.c_str(), percent);
    if (miss > rp.stress_tolerance)
      return target_missed("the " + rp.program + " program ends " + percent +
                           " off its stress targets ('confining pressure' = " +
                           round_trip_string(rp.loading.confining_pressure) + " Pa), more than 'stress tolerance' = " +
                           round_trip_string(rp.stress_tolerance) +
                           ": the servo did not reach them (too high a target for the strain the servo may apply "
                           "per step, or too few steps)");
    return 0;
  }
} // namespace

int main(int argc, char **argv)
{
  ParameterHandler prm;
  RunParameters::declare(prm);
  if (argc == 2 && std::string(argv[1]) == "--print-parameters")
    {
      prm.print_parameters(std::cout, ParameterHandler::PRM);
      return 0;
    }
  if (argc != 2)
    {
      std::fprintf(stderr, "usage: fe2dem-rve case.prm | --print-parameters\n");
      return 2;
    }
  try
    {
      if (!std::ifstream(argv[1]))
        throw InputError(std::string("cannot open the parameter file '") + argv[1] + "'");
      prm.parse_input(argv[1]);
      fe2dem::apps::require_case_entries(prm);
      RunParameters rp;
      rp.parse(prm);
      auto dispatch = [&](auto law) {
        using Law = decltype(law);
        return rp.dimension == 2 ? run<2, Law>(rp, prm) : run<3, Law>(rp, prm);
      };
      return with_contact_law(rp.law, dispatch);
    }
  catch (const dealii::ExceptionBase &e)
    {
      std::ostringstream info;
      e.print_info(info);
      std::fprintf(stderr, "fe2dem-rve: error in the parameter file %s:\n%s\n", argv[1], info.str().c_str());
      return 1;
    }
  catch (const std::exception &e)
    {
      std::fprintf(stderr, "fe2dem-rve: error: %s\n", e.what());
      return 1;
    }
}
