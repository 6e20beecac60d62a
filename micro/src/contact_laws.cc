// Parameter validation and the law registry's names (no deal.II: see parameters.cc for the prm side).
#include <fe2dem/micro/contact_laws.h>
#include <fe2dem/micro/dem_system.h>

namespace fe2dem::micro
{
  std::string contact_law_names()
  {
    std::string names;
    std::apply([&](auto... law) { ((names += (names.empty() ? "" : "|") + std::string(decltype(law)::name)), ...); },
               ContactLaws{});
    return names;
  }

  namespace
  {
    void validate_rolling(const RollingResistance &r)
    {
      require(r.mu_r >= 0.0, "rolling friction", r.mu_r, ">= 0");
      require(r.stiffness >= 0.0, "rolling stiffness", r.stiffness, ">= 0 (0: Ai et al. 2011 estimate)");
    }
  } // namespace

  void LinearSpringDashpot::Parameters::validate() const
  {
    require(kn > 0.0, "normal stiffness", kn, "> 0 N/m");
    require(kt >= 0.0, "tangential stiffness", kt, ">= 0 N/m");
    require(damping_ratio >= 0.0 && damping_ratio < 1.0, "normal damping ratio", damping_ratio, "[0, 1)");
    require(friction >= 0.0, "friction", friction, ">= 0");
    validate_rolling(rolling);
  }

  void HertzMindlin::Parameters::validate() const
  {
    require(youngs_modulus > 0.0, "Young's modulus", youngs_modulus, "> 0 Pa");
    require(poisson_ratio > -1.0 && poisson_ratio < 0.5, "Poisson's ratio", poisson_ratio, "(-1, 0.5)");
    require(damping_ratio >= 0.0 && damping_ratio < 1.0, "normal damping ratio", damping_ratio, "[0, 1)");
    require(friction >= 0.0, "friction", friction, ">= 0");
    validate_rolling(rolling);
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
} // namespace fe2dem::micro
