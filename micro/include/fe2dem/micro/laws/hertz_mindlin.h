// The Hertz-Mindlin law with Coulomb friction (registered in contact_laws.h).
#pragma once

#include <fe2dem/micro/contact_law.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace fe2dem::micro
{
  /// Hertz normal force with Mindlin's no-slip tangential stiffness and Coulomb friction
  /// (Di Renzo & Di Maio, Chem. Eng. Sci. 59 (2004) 525), optional rolling resistance:
  ///   f_n = 4/3 E* sqrt(R*) delta^{3/2} + c_n d(delta)/dt,  c_n = 2 beta sqrt(m* k_n(delta)),
  ///   k_n(delta) = 2 E* sqrt(R* delta),  k_t(delta) = 8 G* sqrt(R* delta),
  ///   E* = E / (2 (1 - nu^2)),  G* = E / (4 (2 - nu)(1 + nu))  (identical particles).
  struct HertzMindlin : WithTangentialSpring
  {
    static constexpr const char *name                  = "hertz mindlin";
    static constexpr const char *prm_subsection        = "Hertz Mindlin";
    static constexpr bool        uses_effective_radius = true;

    struct Parameters
    {
      double            youngs_modulus = 7e10; ///< E, Pa
      double            poisson_ratio  = 0.25; ///< nu
      double            damping_ratio  = 0.0;  ///< beta
      double            friction       = 0.5;  ///< mu
      RollingResistance rolling;

      double effective_modulus() const { return youngs_modulus / (2.0 * (1.0 - poisson_ratio * poisson_ratio)); }
      double effective_shear_modulus() const
      {
        return youngs_modulus / (4.0 * (2.0 - poisson_ratio) * (1.0 + poisson_ratio));
      }
    };

    static std::vector<ParameterEntry<Parameters>> parameter_entries()
    {
      std::vector<ParameterEntry<Parameters>> e{
        {"Young's modulus", "7e10", "E of the particle material, Pa (> 0)",
         [](auto &p) -> auto & { return p.youngs_modulus; }, allowed::positive, "> 0 Pa"},
        {"Poisson's ratio", "0.25", "nu in (-1, 0.5)", [](auto &p) -> auto & { return p.poisson_ratio; },
         [](double nu) { return nu > -1.0 && nu < 0.5; }, "(-1, 0.5)"},
        {"normal damping ratio", "0", "beta in [0,1): c_n = 2 beta sqrt(m* k_n(delta))",
         [](auto &p) -> auto & { return p.damping_ratio; }, allowed::damping_ratio, "[0, 1)"},
        {"friction", "0.5", "Coulomb friction coefficient mu (>= 0)", [](auto &p) -> auto & { return p.friction; },
         allowed::non_negative, ">= 0"}};
      append_rolling_entries(e);
      return e;
    }

    static bool   has_tangential(const Parameters &p) { return p.friction > 0.0; }
    static double normal_stiffness(const Parameters &p, double r_eff, double overlap)
    {
      return 2.0 * p.effective_modulus() * std::sqrt(r_eff * std::max(overlap, 0.0));
    }
    /// 4/3 E* sqrt(R*) delta^{3/2} = 2/3 k_n(delta) delta
    static double elastic_normal_force(const Parameters &p, double r_eff, double overlap)
    {
      return normal_stiffness(p, r_eff, overlap) * overlap * (2.0 / 3.0);
    }
    static double tangential_stiffness(const Parameters &p, double r_eff, double overlap)
    {
      return 8.0 * p.effective_shear_modulus() * std::sqrt(r_eff * std::max(overlap, 0.0));
    }

    template <int dim, class F>
    static ContactForce<dim> compute(const ContactGeometry<dim> &g, const Parameters &p, History<dim> &h,
                                     Rot<dim> &moment, double dt, ContactDissipation *dissipation)
    {
      const double root_a = std::sqrt(g.r_eff * g.overlap); // contact radius a = sqrt(R* delta)
      const double kn     = 2.0 * p.effective_modulus() * root_a;
      const double      vn  = tangent::dot<dim>(g.v_rel, g.n);
      // 4/3 E* sqrt(R*) delta^{3/2} = 2/3 k_n(delta) delta
      ContactForce<dim> out =
        parts::normal_force<dim, F>(g, (2.0 / 3.0) * kn * g.overlap, kn, p.damping_ratio, vn, dt, dissipation);
      if constexpr (F::tangential)
        parts::coulomb_spring<dim, F>(out, h.ft, g, vn, 8.0 * p.effective_shear_modulus() * root_a, p.friction, dt,
                                      dissipation);
      parts::rolling_couple<dim, F>(out, moment, g, p.rolling, kn, dt, dissipation);
      return out;
    }

    template <int dim>
    static double elastic_energy(const Parameters &p, const History<dim> &h, const Rot<dim> & /*moment*/,
                                 double overlap, double r_eff)
    {
      // normal: integral of f_n d(delta) = 8/15 E* sqrt(R*) delta^{5/2}; tangential: |f_t|^2 / (2 k_t)
      const double d  = std::max(overlap, 0.0);
      double       e  = (8.0 / 15.0) * p.effective_modulus() * std::sqrt(r_eff) * std::pow(d, 2.5);
      const double kt = tangential_stiffness(p, r_eff, d);
      if (kt > 0.0)
        e += 0.5 * squared_norm(h.ft) / kt;
      return e;
    }
  };
} // namespace fe2dem::micro
