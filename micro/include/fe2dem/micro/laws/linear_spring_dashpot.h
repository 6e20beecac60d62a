// The linear spring-dashpot law with Coulomb friction (registered in contact_laws.h).
#pragma once

#include <fe2dem/micro/contact_law.h>

#include <algorithm>
#include <vector>

namespace fe2dem::micro
{
  /// Linear spring-dashpot normal force with an incremental tangential spring and Coulomb friction
  /// (Cundall & Strack, Géotechnique 29 (1979) 47), optional rolling resistance.
  ///   f_n = k_n delta + c_n d(delta)/dt,  c_n = 2 beta sqrt(m* k_n)
  ///   f_t <- R f_t - k_t v_t dt,  |f_t| <= mu max(f_n, 0)
  /// The normal force is not clipped, so the restitution coefficient is e = exp(-pi beta / sqrt(1-beta^2))
  /// and the contact duration t_c = pi / (sqrt(k_n/m*) sqrt(1-beta^2)) (Schwager & Pöschel, PRE 78 (2008) 051304).
  struct LinearSpringDashpot : WithTangentialSpring
  {
    static constexpr const char *name                  = "linear";
    static constexpr const char *prm_subsection        = "Linear";
    static constexpr bool        uses_effective_radius = false;

    struct Parameters
    {
      double            kn            = 1e5; ///< normal stiffness, N/m
      double            kt            = 5e4; ///< tangential stiffness, N/m
      double            damping_ratio = 0.0; ///< normal viscous damping ratio beta
      double            friction      = 0.5; ///< Coulomb coefficient mu
      RollingResistance rolling;
    };

    static std::vector<ParameterEntry<Parameters>> parameter_entries()
    {
      std::vector<ParameterEntry<Parameters>> e{
        {"normal stiffness", "1e5", "k_n in N/m (> 0)", [](auto &p) -> auto & { return p.kn; }, allowed::positive,
         "> 0 N/m"},
        {"tangential stiffness", "5e4", "k_t in N/m (>= 0)", [](auto &p) -> auto & { return p.kt; },
         allowed::non_negative, ">= 0 N/m"},
        {"normal damping ratio", "0", "beta in [0,1): c_n = 2 beta sqrt(m* k_n)",
         [](auto &p) -> auto & { return p.damping_ratio; }, allowed::damping_ratio, "[0, 1)"},
        {"friction", "0.5", "Coulomb friction coefficient mu (>= 0)", [](auto &p) -> auto & { return p.friction; },
         allowed::non_negative, ">= 0"}};
      append_rolling_entries(e);
      return e;
    }

    static bool   has_tangential(const Parameters &p) { return p.friction > 0.0 && p.kt > 0.0; }
    static double elastic_normal_force(const Parameters &p, double, double overlap) { return p.kn * overlap; }
    static double normal_stiffness(const Parameters &p, double, double) { return p.kn; }
    static double tangential_stiffness(const Parameters &p, double, double) { return p.kt; }

    template <int dim, class F>
    static ContactForce<dim> compute(const ContactGeometry<dim> &g, const Parameters &p, History<dim> &h,
                                     Rot<dim> &moment, double dt, ContactDissipation *dissipation)
    {
      const double      vn  = tangent::dot<dim>(g.v_rel, g.n); // = -d(delta)/dt
      ContactForce<dim> out = parts::normal_force<dim, F>(g, p.kn * g.overlap, p.kn, p.damping_ratio, vn, dt, dissipation);
      if constexpr (F::tangential)
        parts::coulomb_spring<dim, F>(out, h.ft, g, vn, p.kt, p.friction, dt, dissipation);
      parts::rolling_couple<dim, F>(out, moment, g, p.rolling, p.kn, dt, dissipation);
      return out;
    }

    template <int dim>
    static double elastic_energy(const Parameters &p, const History<dim> &h, const Rot<dim> &moment, double overlap,
                                 double r_eff)
    {
      double e = 0.5 * p.kn * overlap * overlap;
      if (p.kt > 0.0)
        e += 0.5 * squared_norm(h.ft) / p.kt;
      const double kr = has_rolling(p) ? p.rolling.k_r(p.kn, r_eff) : 0.0;
      if (kr > 0.0) // a k_r that underflows to 0 (mu_r = 1e-300) holds no moment and no energy
        e += 0.5 * squared_norm(moment) / kr;
      return e;
    }
  };
} // namespace fe2dem::micro
