// The law registry's names, and the integration parameters' validation (no deal.II: see parameters.cc
// for the prm side).
#include <fe2dem/micro/contact_laws.h>
#include <fe2dem/micro/dem_system.h>

namespace fe2dem::micro
{
  std::string contact_law_names() { return registry_names<ContactLaws>(); }

  std::string contact_law_name(const ContactLawParameters &parameters)
  {
    return with_contact_law(parameters, [](auto law, const auto &) { return std::string(decltype(law)::name); });
  }

  void IntegrationParameters::validate(int dim) const
  {
    require(time_step > 0.0, "time step", time_step, "> 0 s");
    require(density > 0.0, "density", density, "> 0 kg/m^3");
    require(dim == 3 || thickness > 0.0, "thickness", thickness, "> 0 m");
    require(local_damping >= 0.0 && local_damping < 1.0, "local damping", local_damping, "[0, 1)");
    require(skin_ratio > 0.0 && skin_ratio <= 2.0, "verlet skin", skin_ratio, "(0, 2] times the smallest radius");
    require(search_skin_ratio >= skin_ratio && search_skin_ratio <= 4.0, "search skin", search_skin_ratio,
            "[verlet skin, 4] times the smallest radius");
    require(time_step_safety > 0.0 && time_step_safety <= 1.0, "time step safety factor", time_step_safety, "(0, 1]");
    require(coordination_estimate >= 0.0, "coordination for time step", coordination_estimate, ">= 0");
    require(runaway_factor > 1.0, "runaway kinetic energy factor", runaway_factor, "> 1");
  }

  std::string integration_parameter_differences(const IntegrationParameters &a, const IntegrationParameters &b,
                                                const std::string &label)
  {
    std::string out;
    auto        compare = [&](const char *name, double x, double y) {
      if (!(x == y))
        out += (out.empty() ? "" : ", ") + std::string(name) + " = " + round_trip_string(x) + " (" + label + ": " +
               round_trip_string(y) + ")";
    };
    // the prm entries of IntegrationParameters::declare
    compare("time step", a.time_step, b.time_step);
    compare("density", a.density, b.density);
    compare("thickness", a.thickness, b.thickness);
    compare("local damping", a.local_damping, b.local_damping);
    compare("verlet skin", a.skin_ratio, b.skin_ratio);
    compare("search skin", a.search_skin_ratio, b.search_skin_ratio);
    compare("time step safety factor", a.time_step_safety, b.time_step_safety);
    compare("coordination for time step", a.coordination_estimate, b.coordination_estimate);
    compare("kinetic stress", a.kinetic_stress, b.kinetic_stress);
    compare("energy tracking", a.track_energy, b.track_energy);
    compare("runaway kinetic energy factor", a.runaway_factor, b.runaway_factor);
    return out;
  }
} // namespace fe2dem::micro
