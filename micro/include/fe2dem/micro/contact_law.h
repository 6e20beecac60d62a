// The contract of a contact law, and the parts laws compose. A law is a struct (laws/*.h) that defines
//   name                      the prm selection name ("linear"), also stored in state files
//   prm_subsection            the subsection of its parameters ("Linear")
//   uses_effective_radius     compute() reads g.r_eff (else the kernel leaves it 0: no division)
//   Parameters                trivially copyable (state files store its bytes), with the members
//                             friction (mu; preparations set it), damping_ratio (normal dashpot beta;
//                             the critical time step reads it) and rolling (RollingResistance)
//   parameter_entries()       one ParameterEntry per prm entry: name, default, documentation, the
//                             member and its allowed range; declaration, parsing and validation follow
//   History<dim>              plain data, one per contact row (all bytes zero: a new contact)
//   reverse(history)          the history seen with i and j exchanged (a row may flip on re-sorting)
//   has_tangential(p), has_rolling(p)    the scene's features (the kernel is compiled for each)
//   elastic_normal_force(p, r_eff, overlap)   f_n without the dashpot (unbalanced-force ratio)
//   normal_stiffness(p, r_eff, overlap)       d f_n / d overlap (time step, affine tangent)
//   tangential_stiffness(p, r_eff, overlap)   d f_t / d tangential displacement while sticking
//   compute<dim, Features>(geometry, p, history, moment, dt, dissipation)   the force on j, with
//                             fn_viscous, the dashpot's part of f_n (parts::normal_force sets it; the
//                             stress at rest leaves it out; ContactLawContract checks it)
//   elastic_energy<dim>(p, history, moment, overlap, r_eff)                  stored energy
// WithTangentialSpring gives the History, reverse and has_rolling of a law with an incremental
// tangential spring. check_contact_law<Law>() static_asserts all of it; a row in contact_laws.h
// registers the law. The
// rolling-resistance moment is kept by the system beside the history, only when rolling resistance is
// on (a dummy otherwise): a scene without it streams no moment per contact. The kernel in
// dem_system.cc loops over the contacts and calls compute() (DESIGN.md, "micro/").
#pragma once

#include <fe2dem/micro/types.h>

#include <cmath>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace fe2dem::micro
{
  /// Tangential quantities: in 2D a scalar along t = (-n_y, n_x), in 3D a vector normal to n.
  template <int dim>
  using Tangent = Rot<dim>;

  template <int dim>
  struct ContactGeometry
  {
    Vec<dim> n;           ///< unit normal from particle i to particle j
    double   overlap;     ///< r_i + r_j - |l| (> 0 in contact)
    Vec<dim> v_rel;       ///< velocity of j's contact point relative to i's (affine part L l included)
    Rot<dim> omega_i, omega_j; ///< total angular velocities (cell spin included)
    double   r_eff;       ///< r_i r_j / (r_i + r_j), set when the law uses it or rolling resistance is on
    double   m_eff;       ///< m_i m_j / (m_i + m_j)
  };

  template <int dim>
  struct ContactForce
  {
    Vec<dim> f;         ///< force on j (on i: -f), applied at the contact point
    Rot<dim> couple;    ///< pure couple on j (on i: -couple), from rolling resistance
    double   fn;        ///< normal force (> 0 repulsive), for diagnostics
    double   fn_viscous; ///< the dashpot's part of fn (0 without damping): the stress at rest leaves it out
    bool     sliding;   ///< at the Coulomb limit
  };

  /// Dissipation increments of one contact over one step (kept only with energy tracking).
  struct ContactDissipation
  {
    double dashpot  = 0.0;
    double friction = 0.0;
    double rolling  = 0.0;
  };

  /// What a scene needs, decided once per run segment and fixed at compile time in the kernel.
  template <bool tangential_, bool rolling_, bool energy_, bool kinetic_stress_>
  struct Features
  {
    static constexpr bool tangential     = tangential_;     ///< tangential forces, hence torques
    static constexpr bool rolling        = rolling_;        ///< rolling-resistance couples
    static constexpr bool rotation       = tangential_ || rolling_;
    static constexpr bool energy         = energy_;         ///< dissipation bookkeeping
    static constexpr bool kinetic_stress = kinetic_stress_; ///< kinetic term of the average stress
  };

  /// h *= factor, written out in components: Eigen's SSE packets on a 3-vector keep a loop over contacts from
  /// running in SIMD lanes.
  inline void scale_in_place(double &h, double factor) { h *= factor; }
  inline void scale_in_place(Vec<3> &h, double factor)
  {
    for (int k = 0; k < 3; ++k)
      h[k] *= factor;
  }
  /// a = b in components.
  inline void copy_components(double &a, double b) { a = b; }
  inline void copy_components(Vec<3> &a, const Vec<3> &b)
  {
    for (int k = 0; k < 3; ++k)
      a[k] = b[k];
  }
  /// a += s b in components.
  inline void add_scaled(double &a, double s, double b) { a += s * b; }
  inline void add_scaled(Vec<3> &a, double s, const Vec<3> &b)
  {
    for (int k = 0; k < 3; ++k)
      a[k] += s * b[k];
  }

  namespace tangent
  {

    /// h -= k (v - (v.n) n) in components (vn = v.n given): the incremental tangential spring.
    inline void add_spring_increment(double &h, const Vec<2> &v, double, const Vec<2> &n, double k)
    {
      h -= k * (n[0] * v[1] - n[1] * v[0]);
    }
    inline void add_spring_increment(Vec<3> &h, const Vec<3> &v, double vn, const Vec<3> &n, double k)
    {
      for (int a = 0; a < 3; ++a)
        h[a] -= k * (v[a] - vn * n[a]);
    }
    /// f += the tangential force vector of h.
    inline void add_to_force(Vec<2> &f, double h, const Vec<2> &n) { f[0] -= h * n[1], f[1] += h * n[0]; }
    inline void add_to_force(Vec<3> &f, const Vec<3> &h, const Vec<3> &)
    {
      for (int a = 0; a < 3; ++a)
        f[a] += h[a];
    }
    template <int dim>
    inline double dot(const Vec<dim> &a, const Vec<dim> &b)
    {
      double d = 0.0;
      for (int k = 0; k < dim; ++k)
        d += a[k] * b[k];
      return d;
    }

    /// Carries a tangential history with its contact from the last step's plane to the current one: the
    /// rotation of the pair by its mean spin over the step, then the projection onto the plane normal to n
    /// with the magnitude kept (what the normal turned beyond the mean spin: rolling and orbiting). The
    /// spin rotation is the Cayley (midpoint) form R = (I - A/2)^-1 (I + A/2), A = [omega_mean dt]x,
    /// R h = h + 2/(1 + c.c) (c x h + c x (c x h)), c = omega_mean dt / 2: the rotation whose generator the
    /// cell's velocity gradient L = (H' - H) H_mid^-1 / dt is, so that a rigid rotation of the cell turns
    /// every history by exactly the cell's rotation and the stress objectively (issue 27; the frame
    /// rotation of YADE's ScGeom, Šmilauer 2010, sec. 2.2, split there into the normal's turn and the
    /// twist about n, each to first order). In 2D the scalar along t rotates with t exactly.
    inline void rotate_with_contact(double &, const Vec<2> &, double, double, double) {}
    /// Branch-free (selects, no trig): a loop over contacts runs in SIMD lanes.
    inline void rotate_with_contact(Vec<3> &h, const Vec<3> &n, const Vec<3> &omega_i, const Vec<3> &omega_j,
                                    double dt)
    {
      const double q  = 0.25 * dt; // c = (omega_i + omega_j) / 2 * dt / 2
      const double cx = q * (omega_i[0] + omega_j[0]), cy = q * (omega_i[1] + omega_j[1]),
                   cz = q * (omega_i[2] + omega_j[2]);
      const double h0x = h[0], h0y = h[1], h0z = h[2];
      const double ax = cy * h0z - cz * h0y, ay = cz * h0x - cx * h0z, az = cx * h0y - cy * h0x; // c x h
      const double bx = cy * az - cz * ay, by = cz * ax - cx * az, bz = cx * ay - cy * ax;       // c x (c x h)
      const double w  = 2.0 / (1.0 + cx * cx + cy * cy + cz * cz);
      const double hx = h0x + w * (ax + bx), hy = h0y + w * (ay + by), hz = h0z + w * (az + bz);
      const double nx = n[0], ny = n[1], nz = n[2];
      const double hh = hx * hx + hy * hy + hz * hz;
      const double inv_hh = 1.0 / hh;
      const double hn     = hx * nx + hy * ny + hz * nz;
      // rescale to the old magnitude: sqrt(hh / (hh - hn^2)) = 1 / sqrt(1 - y), y = hn^2 / hh; the series
      // for the tiny y of one step (error below 1e-18), exact otherwise
      const double y = hn * hn * inv_hh;
      // y >= 1 (the history along n) and h = 0 (y is NaN) leave a zero history
      const bool   keep         = y < 1.0;
      const double scale_series = 1.0 + y * (0.5 + 0.375 * y);
      const double scale_exact  = 1.0 / std::sqrt(1.0 - y);
      const double scale        = y < 1e-6 ? scale_series : scale_exact;
      h[0] = keep ? scale * (hx - hn * nx) : 0.0;
      h[1] = keep ? scale * (hy - hn * ny) : 0.0;
      h[2] = keep ? scale * (hz - hn * nz) : 0.0;
    }

    /// Rolling: relative rotation rate of j with respect to i, normal to the contact axis in 3D.
    inline double rolling_rate(double omega_i, double omega_j, const Vec<2> &) { return omega_j - omega_i; }
    inline Vec<3> rolling_rate(const Vec<3> &omega_i, const Vec<3> &omega_j, const Vec<3> &n)
    {
      // in components, as scale_in_place
      const double wx = omega_j[0] - omega_i[0], wy = omega_j[1] - omega_i[1], wz = omega_j[2] - omega_i[2];
      const double wn = wx * n[0] + wy * n[1] + wz * n[2];
      return Vec<3>(wx - wn * n[0], wy - wn * n[1], wz - wn * n[2]);
    }

    /// The same tangential force seen from the other particle: the force on i is -f_t; in 2D the
    /// scalar along t = perp(n) keeps its value because t flips with n.
    inline void reverse(double &) {}
    inline void reverse(Vec<3> &ft) { ft = -ft; }

    inline double magnitude(double a) { return std::abs(a); }
    inline double magnitude(const Vec<3> &a) { return std::sqrt(squared_norm(a)); }
  } // namespace tangent

  /// Coulomb cap |h| <= limit; returns true if the contact slides, and the slip (|trial| - limit).
  /// Selects, no branch (h times 1.0 is h): a loop over contacts runs in SIMD lanes.
  template <class T>
  inline bool cap(T &h, double limit, double &excess)
  {
    const double sq     = squared_norm(h);
    const double mag    = std::sqrt(sq);
    const bool   slides = sq > limit * limit;
    const double ratio  = limit / mag, slip = mag - limit;
    const double factor = slides ? ratio : 1.0;
    excess              = slides ? slip : 0.0;
    scale_in_place(h, factor);
    return slides;
  }

  /// The parts a law composes (DESIGN.md: normal, tangential and rolling parts compose inside a law).
  namespace parts
  {
    /// f = (f_el - c_n vn) n with the viscous normal dashpot c_n = 2 beta sqrt(m* k_n); vn = v_rel . n.
    template <int dim, class F>
    inline __attribute__((always_inline)) ContactForce<dim> normal_force(const ContactGeometry<dim> &g, double f_elastic, double kn, double beta, double vn,
                                   double dt, ContactDissipation *dissipation)
    {
      const double      c_n = 2.0 * beta * std::sqrt(g.m_eff * kn);
      const double      fn  = f_elastic - c_n * vn;
      ContactForce<dim> out;
      out.fn         = fn;
      out.fn_viscous = -c_n * vn;
      for (int k = 0; k < dim; ++k)
        out.f[k] = fn * g.n[k];
      out.sliding = false;
      out.couple  = RotationTraits<dim>::zero();
      if constexpr (F::energy)
        dissipation->dashpot += c_n * vn * vn * dt;
      return out;
    }

    /// Incremental tangential spring with Coulomb friction (Cundall & Strack 1979; paper eqs. 46-47):
    /// f_t <- R f_t - k_t v_t dt, |f_t| <= mu max(f_n, 0), the history carried with the contact plane.
    template <int dim, class F>
    inline __attribute__((always_inline)) void coulomb_spring(ContactForce<dim> &out, Tangent<dim> &ft, const ContactGeometry<dim> &g, double vn, double kt,
                        double mu, double dt, ContactDissipation *dissipation)
    {
      const double limit = mu * std::max(out.fn, 0.0); // read before the history is written (no aliasing doubt)
      tangent::rotate_with_contact(ft, g.n, g.omega_i, g.omega_j, dt);
      tangent::add_spring_increment(ft, g.v_rel, vn, g.n, kt * dt);
      double excess = 0.0;
      out.sliding   = cap(ft, limit, excess);
      if constexpr (F::energy) // |f_t| times the slip (excess is 0 unless sliding)
        {
          const double work = tangent::magnitude(ft) * excess / kt;
          dissipation->friction += kt > 0.0 ? work : 0.0;
        }
      tangent::add_to_force(out.f, ft, g.n);
    }
  } // namespace parts

  /// Elastic-plastic spring-dashpot rolling resistance (Ai, Chen, Rotter & Ooi, Powder Technol. 206
  /// (2011) 269, model C without its damper): M_r -= k_r dtheta_r, |M_r| <= mu_r R* f_n, with
  /// k_r = 2.25 k_n mu_r^2 R*^2 (their eq. 14) unless set.
  struct RollingResistance
  {
    double mu_r      = 0.0; ///< rolling friction coefficient (0: off)
    double stiffness = 0.0; ///< k_r in N m/rad (0: Ai et al.'s estimate)

    double k_r(double kn, double r_eff) const
    {
      return stiffness > 0.0 ? stiffness : 2.25 * kn * mu_r * mu_r * r_eff * r_eff;
    }

    template <int dim, class F>
    void apply(Rot<dim> &moment, const ContactGeometry<dim> &g, double kn, double fn, double dt,
               ContactDissipation *dissipation) const
    {
      tangent::rotate_with_contact(moment, g.n, g.omega_i, g.omega_j, dt);
      const double kr = k_r(kn, g.r_eff);
      add_scaled(moment, -kr * dt, tangent::rolling_rate(g.omega_i, g.omega_j, g.n));
      double excess = 0.0;
      cap(moment, mu_r * g.r_eff * std::max(fn, 0.0), excess);
      if constexpr (F::energy) // excess is 0 unless the moment is at its cap
        {
          const double work = tangent::magnitude(moment) * excess / kr;
          dissipation->rolling += kr > 0.0 ? work : 0.0;
        }
    }
  };
  /// What the laws with an incremental tangential spring share (a law inherits it): the spring's history,
  /// its reversal, and rolling resistance switched on by its coefficient.
  struct WithTangentialSpring
  {
    template <int dim>
    struct History
    {
      Tangent<dim> ft; ///< tangential spring force on j
    };

    template <int dim>
    static void reverse(History<dim> &h)
    {
      tangent::reverse(h.ft);
    }

    template <class P>
    static bool has_rolling(const P &p)
    {
      return p.rolling.mu_r > 0.0;
    }
  };

  /// The history of a new contact: all bytes zero.
  template <class History>
  History zero_history()
  {
    History h;
    std::memset(static_cast<void *>(&h), 0, sizeof(History));
    return h;
  }

  namespace parts
  {
    /// The rolling-resistance couple of a law whose normal stiffness is kn (none without F::rolling).
    template <int dim, class F>
    inline __attribute__((always_inline)) void rolling_couple(ContactForce<dim> &out, Rot<dim> &moment,
                                                              const ContactGeometry<dim> &g,
                                                              const RollingResistance &rolling, double kn, double dt,
                                                              ContactDissipation *dissipation)
    {
      if constexpr (F::rolling)
        {
          rolling.apply<dim, F>(moment, g, kn, out.fn, dt, dissipation);
          copy_components(out.couple, moment); // not Eigen's SSE copy: see scale_in_place
        }
    }
  } // namespace parts

  /// One prm entry of a law's parameters: declared with its default and documentation, parsed into
  /// the member that field() names, validated against valid() (InputError naming it and `allowed`).
  template <class P>
  struct ParameterEntry
  {
    const char *name;
    const char *default_value;
    const char *documentation;
    double &(*field)(P &);
    const double &(*value)(const P &);
    bool (*valid)(double);
    const char *allowed;

    /// field: a generic lambda [](auto &p) -> auto & { return p.member; }
    template <class Field>
    ParameterEntry(const char *name_, const char *default_, const char *documentation_, Field f,
                   bool (*valid_)(double), const char *allowed_)
      : name(name_), default_value(default_), documentation(documentation_), field(f), value(f), valid(valid_),
        allowed(allowed_)
    {}
  };

  /// Ranges for ParameterEntry::valid.
  namespace allowed
  {
    inline bool positive(double x) { return x > 0.0; }
    inline bool non_negative(double x) { return x >= 0.0; }
    inline bool damping_ratio(double x) { return x >= 0.0 && x < 1.0; }
  } // namespace allowed

  /// The entries of RollingResistance, for a law whose Parameters has a member `rolling`.
  template <class P>
  void append_rolling_entries(std::vector<ParameterEntry<P>> &entries)
  {
    entries.push_back({"rolling friction", "0", "Rolling-resistance coefficient mu_r (0: off)",
                       [](auto &p) -> auto & { return p.rolling.mu_r; }, allowed::non_negative, ">= 0"});
    entries.push_back({"rolling stiffness", "0", "Rolling stiffness k_r in N m/rad (0: 2.25 k_n mu_r^2 R*^2, Ai et al. 2011)",
                       [](auto &p) -> auto & { return p.rolling.stiffness; }, allowed::non_negative,
                       ">= 0 (0: Ai et al. 2011 estimate)"});
  }

  /// Throws InputError naming the first entry of Law's parameters out of its range.
  template <class Law>
  void validate_law_parameters(const typename Law::Parameters &p)
  {
    for (const auto &e : Law::parameter_entries())
      require(e.valid(e.value(p)), e.name, e.value(p), e.allowed);
  }

  /// Compile-time check of the contract at the head of this file (called where the registry is read).
  template <class Law>
  constexpr bool check_contact_law()
  {
    using P = typename Law::Parameters;
    static_assert(std::is_same_v<std::decay_t<decltype(Law::name)>, const char *>, "a law needs a name");
    static_assert(std::is_same_v<std::decay_t<decltype(Law::prm_subsection)>, const char *>,
                  "a law needs prm_subsection");
    static_assert(std::is_same_v<std::decay_t<decltype(Law::uses_effective_radius)>, bool>,
                  "a law says whether compute() reads r_eff");
    static_assert(std::is_trivially_copyable_v<P>, "Parameters are stored as bytes in state files");
    static_assert(std::is_same_v<decltype(P::friction), double>, "Parameters::friction (mu) is read by preparations");
    static_assert(std::is_same_v<decltype(P::damping_ratio), double>,
                  "Parameters::damping_ratio is read by the critical time step (and > 0 turns the viscous stress on)");
    static_assert(std::is_same_v<decltype(P::rolling), RollingResistance>, "Parameters::rolling");
    static_assert(std::is_same_v<decltype(Law::parameter_entries()), std::vector<ParameterEntry<P>>>,
                  "parameter_entries() lists the prm entries");
    // plain data of doubles and Eigen vectors (not trivially copyable to the compiler, but stored, merged
    // and compared as bytes per contact row)
    static_assert(std::is_trivially_destructible_v<typename Law::template History<2>> &&
                    std::is_standard_layout_v<typename Law::template History<2>> &&
                    std::is_trivially_destructible_v<typename Law::template History<3>> &&
                    std::is_standard_layout_v<typename Law::template History<3>>,
                  "History<dim> is a plain aggregate of numbers (stored per contact row)");
    static_assert(std::is_same_v<decltype(Law::template reverse<2>(std::declval<typename Law::template History<2> &>())), void>,
                  "reverse(History<2> &)");
    static_assert(std::is_same_v<decltype(Law::template reverse<3>(std::declval<typename Law::template History<3> &>())), void>,
                  "reverse(History<3> &)");
    static_assert(std::is_same_v<decltype(Law::has_tangential(std::declval<const P &>())), bool>, "has_tangential(p)");
    static_assert(std::is_same_v<decltype(Law::has_rolling(std::declval<const P &>())), bool>, "has_rolling(p)");
    static_assert(std::is_same_v<decltype(Law::elastic_normal_force(std::declval<const P &>(), 1.0, 1.0)), double>,
                  "elastic_normal_force(p, r_eff, overlap)");
    static_assert(std::is_same_v<decltype(Law::normal_stiffness(std::declval<const P &>(), 1.0, 1.0)), double>,
                  "normal_stiffness(p, r_eff, overlap)");
    static_assert(std::is_same_v<decltype(Law::tangential_stiffness(std::declval<const P &>(), 1.0, 1.0)), double>,
                  "tangential_stiffness(p, r_eff, overlap)");
    using F = Features<true, true, true, false>;
    static_assert(std::is_same_v<decltype(Law::template compute<2, F>(
                                   std::declval<const ContactGeometry<2> &>(), std::declval<const P &>(),
                                   std::declval<typename Law::template History<2> &>(), std::declval<Rot<2> &>(), 1.0,
                                   std::declval<ContactDissipation *>())),
                                 ContactForce<2>>,
                  "compute<dim, Features>(geometry, p, history, moment, dt, dissipation)");
    static_assert(std::is_same_v<decltype(Law::template compute<3, F>(
                                   std::declval<const ContactGeometry<3> &>(), std::declval<const P &>(),
                                   std::declval<typename Law::template History<3> &>(), std::declval<Rot<3> &>(), 1.0,
                                   std::declval<ContactDissipation *>())),
                                 ContactForce<3>>,
                  "compute<3, Features>");
    static_assert(std::is_same_v<decltype(Law::template elastic_energy<3>(
                                   std::declval<const P &>(), std::declval<const typename Law::template History<3> &>(),
                                   std::declval<const Rot<3> &>(), 1.0, 1.0)),
                                 double>,
                  "elastic_energy<dim>(p, history, moment, overlap, r_eff)");
    return true;
  }
} // namespace fe2dem::micro
