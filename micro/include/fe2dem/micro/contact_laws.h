// The contact laws shipped with fe2dem. Adding one = one struct here + one row in ContactLaws below.
#pragma once

#include <fe2dem/micro/contact_law.h>

#include <string>
#include <tuple>

namespace dealii
{
  class ParameterHandler;
}

namespace fe2dem::micro
{
  /// Linear spring-dashpot normal force with an incremental tangential spring and Coulomb friction
  /// (Cundall & Strack, Géotechnique 29 (1979) 47), optional rolling resistance.
  ///   f_n = k_n delta + c_n d(delta)/dt,  c_n = 2 beta sqrt(m* k_n)
  ///   f_t <- R f_t - k_t v_t dt,  |f_t| <= mu max(f_n, 0)
  /// The normal force is not clipped, so the restitution coefficient is e = exp(-pi beta / sqrt(1-beta^2))
  /// and the contact duration t_c = pi / (sqrt(k_n/m*) sqrt(1-beta^2)) (Schwager & Pöschel, PRE 78 (2008) 051304).
  struct LinearSpringDashpot
  {
    static constexpr const char *name                  = "linear";
    static constexpr bool        uses_effective_radius = false; ///< compute() reads g.r_eff (else it is 0)

    struct Parameters
    {
      double            kn            = 1e5; ///< normal stiffness, N/m
      double            kt            = 5e4; ///< tangential stiffness, N/m
      double            damping_ratio = 0.0; ///< normal viscous damping ratio beta
      double            friction      = 0.5; ///< Coulomb coefficient mu
      RollingResistance rolling;

      void        validate() const;
      static void declare(dealii::ParameterHandler &prm);
      void        parse(dealii::ParameterHandler &prm);
    };

    template <int dim>
    struct History
    {
      Tangent<dim> ft; ///< tangential spring force on j
    };

    /// The history seen with i and j exchanged (a contact row may flip on re-sorting).
    template <int dim>
    static void reverse(History<dim> &h)
    {
      tangent::reverse(h.ft);
    }

    static bool   has_tangential(const Parameters &p) { return p.friction > 0.0 && p.kt > 0.0; }
    static bool   has_rolling(const Parameters &p) { return p.rolling.mu_r > 0.0; }
    /// Largest contact stiffness (normal or tangential) near the given overlap, for the time step.
    static double stiffness_scale(const Parameters &p, double /*r_eff*/, double /*overlap*/)
    {
      return std::max(p.kn, p.kt);
    }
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
      if constexpr (F::rolling)
        {
          p.rolling.apply<dim, F>(moment, g, p.kn, out.fn, dt, dissipation);
          copy_components(out.couple, moment); // not Eigen's SSE copy: see scale_in_place
        }
      return out;
    }

    /// Stored elastic energy of the contact (for the energy balance).
    template <int dim>
    static double elastic_energy(const Parameters &p, const History<dim> &h, const Rot<dim> &moment, double overlap,
                                 double r_eff)
    {
      double e = 0.5 * p.kn * overlap * overlap;
      if (p.kt > 0.0)
        e += 0.5 * squared_norm(h.ft) / p.kt;
      if (has_rolling(p))
        e += 0.5 * squared_norm(moment) / p.rolling.k_r(p.kn, r_eff);
      return e;
    }
  };

  /// Hertz normal force with Mindlin's no-slip tangential stiffness and Coulomb friction
  /// (Di Renzo & Di Maio, Chem. Eng. Sci. 59 (2004) 525), optional rolling resistance:
  ///   f_n = 4/3 E* sqrt(R*) delta^{3/2} + c_n d(delta)/dt,  c_n = 2 beta sqrt(m* k_n(delta)),
  ///   k_n(delta) = 2 E* sqrt(R* delta),  k_t(delta) = 8 G* sqrt(R* delta),
  ///   E* = E / (2 (1 - nu^2)),  G* = E / (4 (2 - nu)(1 + nu))  (identical particles).
  struct HertzMindlin
  {
    static constexpr const char *name                  = "hertz mindlin";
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
      void        validate() const;
      static void declare(dealii::ParameterHandler &prm);
      void        parse(dealii::ParameterHandler &prm);
    };

    template <int dim>
    struct History
    {
      Tangent<dim> ft; ///< tangential spring force on j
    };

    /// The history seen with i and j exchanged (a contact row may flip on re-sorting).
    template <int dim>
    static void reverse(History<dim> &h)
    {
      tangent::reverse(h.ft);
    }

    static bool   has_tangential(const Parameters &p) { return p.friction > 0.0; }
    static bool   has_rolling(const Parameters &p) { return p.rolling.mu_r > 0.0; }
    static double normal_stiffness(const Parameters &p, double r_eff, double overlap)
    {
      return 2.0 * p.effective_modulus() * std::sqrt(r_eff * std::max(overlap, 0.0));
    }
    static double tangential_stiffness(const Parameters &p, double r_eff, double overlap)
    {
      return 8.0 * p.effective_shear_modulus() * std::sqrt(r_eff * std::max(overlap, 0.0));
    }
    static double stiffness_scale(const Parameters &p, double r_eff, double overlap)
    {
      return std::max(normal_stiffness(p, r_eff, overlap), tangential_stiffness(p, r_eff, overlap));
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
      if constexpr (F::rolling)
        {
          p.rolling.apply<dim, F>(moment, g, kn, out.fn, dt, dissipation);
          copy_components(out.couple, moment); // not Eigen's SSE copy: see scale_in_place
        }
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

  /// The registry: one row per law (DESIGN.md). Laws are chosen by name in the prm.
  using ContactLaws = std::tuple<LinearSpringDashpot, HertzMindlin>;

  /// Calls visitor(Law{}) for the law whose name matches; throws InputError listing the names otherwise.
  template <class Visitor>
  decltype(auto) with_contact_law(const std::string &name, Visitor &&visitor);

  std::string contact_law_names(); ///< "linear|hertz mindlin", for prm patterns and messages
} // namespace fe2dem::micro

#include <fe2dem/micro/contact_laws.impl.h>
