// Validation and ParameterHandler declare/parse of the micro/ parameter aggregates. This is the only
// micro/ translation unit that includes a deal.II header (base only, no FE).
#include <fe2dem/micro/contact_laws.h>
#include <fe2dem/micro/dem_system.h>

#include <deal.II/base/parameter_handler.h>

namespace fe2dem::micro
{
  using dealii::ParameterHandler;
  using dealii::Patterns::Bool;
  using dealii::Patterns::Double;

  namespace
  {
    void declare_rolling(ParameterHandler &prm)
    {
      prm.declare_entry("rolling friction", "0", Double(0), "Rolling-resistance coefficient mu_r (0: off)");
      prm.declare_entry("rolling stiffness", "0", Double(0),
                        "Rolling stiffness k_r in N m/rad (0: 2.25 k_n mu_r^2 R*^2, Ai et al. 2011)");
    }
    void parse_rolling(ParameterHandler &prm, RollingResistance &r)
    {
      r.mu_r      = prm.get_double("rolling friction");
      r.stiffness = prm.get_double("rolling stiffness");
    }
  } // namespace


  void LinearSpringDashpot::Parameters::declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Linear");
    prm.declare_entry("normal stiffness", "1e5", Double(), "k_n in N/m (> 0)");
    prm.declare_entry("tangential stiffness", "5e4", Double(), "k_t in N/m (>= 0)");
    prm.declare_entry("normal damping ratio", "0", Double(), "beta in [0,1): c_n = 2 beta sqrt(m* k_n)");
    prm.declare_entry("friction", "0.5", Double(), "Coulomb friction coefficient mu (>= 0)");
    declare_rolling(prm);
    prm.leave_subsection();
  }

  void LinearSpringDashpot::Parameters::parse(ParameterHandler &prm)
  {
    prm.enter_subsection("Linear");
    kn            = prm.get_double("normal stiffness");
    kt            = prm.get_double("tangential stiffness");
    damping_ratio = prm.get_double("normal damping ratio");
    friction      = prm.get_double("friction");
    parse_rolling(prm, rolling);
    prm.leave_subsection();
    validate();
  }


  void HertzMindlin::Parameters::declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Hertz Mindlin");
    prm.declare_entry("Young's modulus", "7e10", Double(), "E of the particle material, Pa (> 0)");
    prm.declare_entry("Poisson's ratio", "0.25", Double(), "nu in (-1, 0.5)");
    prm.declare_entry("normal damping ratio", "0", Double(), "beta in [0,1): c_n = 2 beta sqrt(m* k_n(delta))");
    prm.declare_entry("friction", "0.5", Double(), "Coulomb friction coefficient mu (>= 0)");
    declare_rolling(prm);
    prm.leave_subsection();
  }

  void HertzMindlin::Parameters::parse(ParameterHandler &prm)
  {
    prm.enter_subsection("Hertz Mindlin");
    youngs_modulus = prm.get_double("Young's modulus");
    poisson_ratio  = prm.get_double("Poisson's ratio");
    damping_ratio  = prm.get_double("normal damping ratio");
    friction       = prm.get_double("friction");
    parse_rolling(prm, rolling);
    prm.leave_subsection();
    validate();
  }


  void IntegrationParameters::declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Integration");
    prm.declare_entry("time step", "1e-6", Double(), "DEM time step, s; refused above the safety factor times "
                                                    "the critical time step estimate");
    prm.declare_entry("density", "2650", Double(), "Particle density, kg/m^3");
    prm.declare_entry("thickness", "1", Double(), "2D only: disk thickness, m (mass pi rho r^2 t; stress per "
                                                  "unit length divided by t)");
    prm.declare_entry("local damping", "0", Double(), "Cundall's local non-viscous damping coefficient, [0,1)");
    prm.declare_entry("verlet skin", "0.03", Double(),
                      "Verlet skin divided by the smallest radius, (0,2]: the force pass tests the pairs within "
                      "r_i + r_j + skin, taken again from the search rows when particles have moved by half of it");
    prm.declare_entry("search skin", "0.4", Double(),
                      "Skin of the linked-cell search divided by the smallest radius, [verlet skin, 4]: a new "
                      "search (and spatial re-sort) only when the motion since the last one nears the difference");
    prm.declare_entry("time step safety factor", "0.9", Double(), "(0,1]");
    prm.declare_entry("coordination for time step", "0", Double(),
                      "Coordination number assumed by the critical time step before contacts exist (0: 2 dim + 1)");
    prm.declare_entry("kinetic stress", "false", Bool(), "Add the kinetic term of velocity fluctuations to the stress");
    prm.declare_entry("energy tracking", "false", Bool(), "Keep the energy balance (costs a little per contact)");
    prm.declare_entry("runaway kinetic energy factor", "100", Double(),
                      "Kinetic energy above this factor times the energy supplied stops the run");
    prm.leave_subsection();
  }

  void IntegrationParameters::parse(ParameterHandler &prm)
  {
    prm.enter_subsection("Integration");
    time_step             = prm.get_double("time step");
    density               = prm.get_double("density");
    thickness             = prm.get_double("thickness");
    local_damping         = prm.get_double("local damping");
    skin_ratio            = prm.get_double("verlet skin");
    search_skin_ratio     = prm.get_double("search skin");
    time_step_safety      = prm.get_double("time step safety factor");
    coordination_estimate = prm.get_double("coordination for time step");
    kinetic_stress        = prm.get_bool("kinetic stress");
    track_energy          = prm.get_bool("energy tracking");
    runaway_factor        = prm.get_double("runaway kinetic energy factor");
    prm.leave_subsection();
  }
} // namespace fe2dem::micro
