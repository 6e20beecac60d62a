// ParameterHandler declare/parse of the micro/ parameter aggregates and of the contact laws' entries. This is the only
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
    template <class Law>
    void declare_law(ParameterHandler &prm)
    {
      prm.enter_subsection(Law::prm_subsection);
      for (const auto &e : Law::parameter_entries())
        prm.declare_entry(e.name, e.default_value, Double(), e.documentation);
      prm.leave_subsection();
    }
  } // namespace

  void declare_contact_laws(ParameterHandler &prm)
  {
    std::apply([&](auto... law) { (declare_law<decltype(law)>(prm), ...); }, ContactLaws{});
  }

  ContactLawParameters parse_contact_law(ParameterHandler &prm, const std::string &name)
  {
    return with_contact_law(name, [&](auto law) -> ContactLawParameters {
      using Law = decltype(law);
      typename Law::Parameters p;
      prm.enter_subsection(Law::prm_subsection);
      for (const auto &e : Law::parameter_entries())
        e.field(p) = prm.get_double(e.name);
      prm.leave_subsection();
      validate_law_parameters<Law>(p);
      return p;
    });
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
    // every range where it is read, also of entries a program overrides before use (issue 28: a local
    // damping of 5 ran, unused); the 2D thickness when the system is built, which knows the dimension
    validate(3);
  }
} // namespace fe2dem::micro
