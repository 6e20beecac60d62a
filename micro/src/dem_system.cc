#include <fe2dem/micro/dem_system.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <sstream>
#include <tuple>
#include <type_traits>

namespace fe2dem::micro
{
  namespace
  {
    /// Calls fn(Features<...>{}) with the four run-time switches turned into compile-time constants, so
    /// that the inner loops carry no branch for what the scene does not need.
    template <class Fn>
    void with_features(bool tangential, bool rolling, bool energy, bool kinetic, Fn &&fn)
    {
      auto b4 = [&](auto t, auto r, auto e) {
        if (kinetic)
          fn(Features<decltype(t)::value, decltype(r)::value, decltype(e)::value, true>{});
        else
          fn(Features<decltype(t)::value, decltype(r)::value, decltype(e)::value, false>{});
      };
      auto b3 = [&](auto t, auto r) {
        if (energy)
          b4(t, r, std::true_type{});
        else
          b4(t, r, std::false_type{});
      };
      auto b2 = [&](auto t) {
        if (rolling)
          b3(t, std::true_type{});
        else
          b3(t, std::false_type{});
      };
      if (tangential)
        b2(std::true_type{});
      else
        b2(std::false_type{});
    }

    inline double sign(double a) { return (a > 0.0) - (a < 0.0); }
    inline void   damp(double &f, double v, double alpha) { f -= alpha * std::abs(f) * sign(v); }
    inline void   damp(Vec<3> &f, const Vec<3> &v, double alpha)
    {
      for (int k = 0; k < 3; ++k)
        f[k] -= alpha * std::abs(f[k]) * sign(v[k]);
    }
    inline void damp(Vec<2> &f, const Vec<2> &v, double alpha)
    {
      for (int k = 0; k < 2; ++k)
        f[k] -= alpha * std::abs(f[k]) * sign(v[k]);
    }
  } // namespace

  void check_time_step(double time_step, double critical, double safety)
  {
    if (!(time_step > 0.0) || !std::isfinite(time_step))
      throw InputError("invalid value " + std::to_string(time_step) + " for parameter 'time step': allowed > 0");
    if (time_step > safety * critical)
      {
        std::ostringstream msg;
        msg << "parameter 'time step' = " << time_step << " s is above the critical time step estimate "
            << critical << " s times the safety factor " << safety << " (= " << safety * critical
            << " s); reduce the time step or the contact stiffness, or raise the density";
        throw InputError(msg.str());
      }
    if (time_step < 1e-6 * critical) // a unit typo, not a study: a million steps where one would do
      {
        std::ostringstream msg;
        msg << "parameter 'time step' = " << time_step << " s is below 1e-6 times the critical time step estimate "
            << critical << " s: a run would take a million times the steps it needs (a unit typo?)";
        throw InputError(msg.str());
      }
  }

  template <int dim, class Law>
  DemSystem<dim, Law>::DemSystem(const PeriodicCell<dim> &cell, const std::vector<Vec<dim>> &positions,
                                 const std::vector<double> &radii, const LawParameters &law,
                                 const IntegrationParameters &integration)
    : cell_(cell), law_(law), integration_(integration)
  {
    validate_law_parameters<Law>(law_);
    integration_.validate(dim);
    if (positions.size() != radii.size())
      throw InputError("packing: " + std::to_string(positions.size()) + " positions but " +
                       std::to_string(radii.size()) + " radii");
    if (positions.empty())
      throw InputError("packing: no particles");
    const std::size_t n = positions.size();
    p_.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      {
        if (!(radii[i] > 0.0) || !std::isfinite(radii[i]))
          throw InputError("packing: particle " + std::to_string(i) + " has radius " + std::to_string(radii[i]) +
                           " (allowed > 0)");
        p_.s[i]      = cell_.to_reduced(positions[i]);
        p_.radius[i] = radii[i];
        p_.id[i]     = static_cast<uint32_t>(i);
      }
    p_.set_material(integration_.density, integration_.thickness);
    max_radius_ = *std::max_element(radii.begin(), radii.end());
    skin_       = integration_.skin_ratio * *std::min_element(radii.begin(), radii.end());
    rebuild_neighbor_list();
    check_time_step(integration_.time_step, critical_time_step(), integration_.time_step_safety);
    reset_energy_balance();
  }

  template <int dim>
  Mat<dim> constant_velocity_gradient_path(const Mat<dim> &L, double t, const Mat<dim> &H0)
  {
    const Mat<dim> Lt = L * t;
    return Lt.exp() * H0; // dH/dt = L H  =>  H(t) = exp(L t) H0
  }
  template Mat<2> constant_velocity_gradient_path<2>(const Mat<2> &, double, const Mat<2> &);
  template Mat<3> constant_velocity_gradient_path<3>(const Mat<3> &, double, const Mat<3> &);

  template <int dim, class Law>
  std::size_t DemSystem<dim, Law>::index_of(uint32_t id) const
  {
    for (std::size_t i = 0; i < p_.size(); ++i)
      if (p_.id[i] == id)
        return i;
    throw std::out_of_range("no particle with id " + std::to_string(id));
  }

  template <int dim, class Law>
  void DemSystem<dim, Law>::set_law_parameters(const LawParameters &law)
  {
    validate_law_parameters<Law>(law);
    law_ = law;
    if (!Law::has_rolling(law_))
      rolling_moment_.clear();
    else if (rolling_moment_.size() != pairs_.size())
      rolling_moment_.assign(pairs_.size(), RotationTraits<dim>::zero());
    check_time_step(integration_.time_step, critical_time_step(), integration_.time_step_safety);
  }

  template <int dim, class Law>
  void DemSystem<dim, Law>::set_local_damping(double alpha)
  {
    require(alpha >= 0.0 && alpha < 1.0, "local damping", alpha, "[0, 1)");
    integration_.local_damping = alpha;
  }

  namespace
  {
    /// Central differences on q'' + 2 zeta omega q' + omega^2 q = 0 with the damping force at the
    /// half-step velocity are stable for dt < (2/omega)(sqrt(1 + zeta^2) - zeta) (Belytschko, Liu & Moran,
    /// Nonlinear Finite Elements for Continua and Structures, 2000, eq. 6.3.14).
    inline double central_difference_limit(double omega2, double zeta)
    {
      return 2.0 / std::sqrt(omega2) * (std::sqrt(1.0 + zeta * zeta) - zeta);
    }
  } // namespace

  // Central-difference stability: dt < 2/omega_max, reduced by viscous damping to
  // dt < (2/omega_max)(sqrt(1 + beta^2) - beta) (Belytschko, Liu & Moran, Nonlinear Finite Elements
  // for Continua and Structures, 2000, eq. 6.3.14). omega_max is estimated for an isotropic contact
  // network: sum_c n (x) n ~ (Z/dim) I per particle, the fastest mode moving neighbours in antiphase
  // (a factor 2), the lightest particle and the stiffest contact spring; a tangential spring acts on
  // translation and rotation, 1/m + r^2/I = (1 + m r^2 / I)/m. So dt_c falls with stiffness, grows with
  // density, falls with coordination and with damping (lecture week 7, quiz on the critical time step).
  template <int dim, class Law>
  double DemSystem<dim, Law>::critical_time_step() const
  {
    const double network = network_critical_time_step();
    return std::isfinite(network) ? network : prospective_critical_time_step();
  }

  template <int dim, class Law>
  double DemSystem<dim, Law>::prospective_critical_time_step() const
  {
    std::size_t lightest = 0;
    for (std::size_t i = 1; i < p_.size(); ++i)
      if (p_.mass[i] < p_.mass[lightest])
        lightest = i;
    const double m     = p_.mass[lightest];
    const double r     = p_.radius[lightest];
    const double z_est = integration_.coordination_estimate > 0.0 ? integration_.coordination_estimate : 2.0 * dim + 1.0;
    const double z     = std::max(z_est, 2.0 * static_cast<double>(n_touching_) / p_.size());
    // overlap for overlap-dependent (Hertz) stiffness: 1% of the radius, or the largest present
    double overlap = 0.01 * r;
    if (forces_current_)
      overlap = std::max(overlap, diagnostics().max_overlap_ratio * 0.5 * r);
    const double kn       = Law::normal_stiffness(law_, 0.5 * r, overlap);
    const double rotation = 1.0 + 1.0 / Particles<dim>::inertia_factor();
    double       k        = kn;
    if (Law::has_tangential(law_))
      k = std::max(k, Law::tangential_stiffness(law_, 0.5 * r, overlap) * rotation);
    return central_difference_limit(2.0 * z / dim * k / m, law_.damping_ratio);
  }


  // The stability limit from each particle's own contacts (issue 29; YADE's GlobalStiffnessTimeStepper
  // takes sqrt(m/K) per body the same way). Particle i's modes: the eigenpairs (omega^2, v) of
  // M_i^-1/2 K_i M_i^-1/2, K_i the springs of i's contacts on its translation and rotation (normal k_n n n^T;
  // the sticking tangential spring k_t b^T b, b = [-P_t, a_i [n]x] the contact point's tangential motion;
  // rolling k_r P_t), each weighted by 1 + sqrt(m_i / m_j): the neighbour moving in antiphase, the
  // off-diagonal block of i's Gershgorin row over its diagonal one (2 for equal masses: a chain's
  // omega_max^2 = 4 k/m). The normal dashpots (c_n = 2 beta sqrt(m* k_n), same weights) damp the modes,
  // each with zeta = v^T C~ v / (2 omega). dt_c = min over particles and modes of the central-difference
  // limit; infinite without contacts. Checked against the linearized limit (time_step_limit.h) and the
  // runs' own (doc/results/2026-12-24-time-step.md).
  template <int dim, class Law>
  double DemSystem<dim, Law>::network_critical_time_step() const
  {
    constexpr int nd = dim + n_rot;
    using Block      = Eigen::Matrix<double, nd, nd>;
    // per particle: the translation block K_uu, the rotation block K_tt (their couplings: 2D, the column
    // sum_c w k_t a t; 3D, K_ut = -[s]x with s = sum_c w k_t a n, since b^T b has -a P_t [n]x = -a [n]x)
    struct Springs
    {
      Mat<dim> uu = Mat<dim>::Zero(), dashpots = Mat<dim>::Zero();
      Vec<dim> coupling    = Vec<dim>::Zero();
      double   tt_diagonal = 0; // 2D only
      Mat<3>   tt = Mat<3>::Zero(); // 3D only
    };
    std::vector<Springs> K(p_.size());
    std::vector<char>    touched(p_.size(), 0);
    const bool   tangential = Law::has_tangential(law_), rolling = Law::has_rolling(law_);
    const double beta       = law_.damping_ratio;
    for_each_touching([&](uint32_t i, uint32_t j, const Vec<dim> &, const Vec<dim> &n, double overlap, double r_eff) {
      const double kn = Law::normal_stiffness(law_, r_eff, overlap);
      const double kt = tangential ? Law::tangential_stiffness(law_, r_eff, overlap) : 0.0;
      const double kr = rolling ? law_.rolling.k_r(kn, r_eff) : 0.0;
      const double cn = beta > 0.0 ? 2.0 * beta * std::sqrt(kn * p_.mass[i] * p_.mass[j] / (p_.mass[i] + p_.mass[j])) : 0.0;
      const Mat<dim> nn = n * n.transpose();
      for (const auto &[p, q, sign] : {std::tuple{i, j, 1.0}, std::tuple{j, i, -1.0}})
        {
          const double w = 1.0 + std::sqrt(p_.mass[p] / p_.mass[q]);
          const double a = p_.radius[p] - 0.5 * overlap;
          Springs     &k = K[p];
          touched[p]     = 1;
          k.uu += w * (kt * Mat<dim>::Identity() + (kn - kt) * nn);
          if (cn > 0.0)
            k.dashpots += w * cn * nn;
          if constexpr (dim == 2)
            {
              // b = [t; a], t = perp(n_p) with n_p = sign n toward the neighbour
              k.coupling += w * kt * a * sign * Vec<2>(-n[1], n[0]);
              k.tt_diagonal += w * (kt * a * a + kr);
            }
          else
            {
              k.coupling += w * kt * a * sign * n;
              k.tt += w * (kt * a * a + kr) * (Mat<3>::Identity() - nn);
            }
        }
    });
    auto block_of = [&](std::size_t p) {
      const Springs &k = K[p];
      Block          b;
      if constexpr (dim == 2)
        b << k.uu(0, 0), k.uu(0, 1), k.coupling[0], k.uu(1, 0), k.uu(1, 1), k.coupling[1], k.coupling[0], k.coupling[1],
          k.tt_diagonal;
      else
        {
          const Vec<3> &c = k.coupling; // K_ut = -[c]x, K_tu = [c]x
          Mat<3>        cx;
          cx << 0, -c[2], c[1], c[2], 0, -c[0], -c[1], c[0], 0;
          b << k.uu, -cx, cx, k.tt;
        }
      Eigen::Matrix<double, nd, 1> scale;
      scale.template head<dim>().setConstant(std::sqrt(p_.inv_mass[p]));
      scale.template tail<n_rot>().setConstant(std::sqrt(p_.inv_inertia[p]));
      return Block(scale.asDiagonal() * b * scale.asDiagonal());
    };
    // a lower bound of each particle's limit: with [A_uu B; B^T A_tt] = A, omega^2 <= w2 = (a + t)/2 +
    // sqrt(((a - t)/2)^2 + |B|^2) (a, t the blocks' largest eigenvalues; |B| = |coupling| / sqrt(m I)) and
    // omega zeta <= c = tr C~ / 2, so 2/omega (sqrt(1 + zeta^2) - zeta) = 2/(sqrt(omega^2 + (omega zeta)^2)
    // + omega zeta) >= 2/(sqrt(w2 + c^2) + c): the eigenproblem only while that is below the least limit
    auto largest = [](const auto &M) {
      Eigen::SelfAdjointEigenSolver<std::decay_t<decltype(M)>> eig;
      eig.computeDirect(M, Eigen::EigenvaluesOnly);
      return eig.eigenvalues().maxCoeff();
    };
    std::vector<std::pair<double, uint32_t>> bound;
    bound.reserve(p_.size());
    for (std::size_t p = 0; p < p_.size(); ++p)
      if (touched[p])
        {
          const Springs &k = K[p];
          const double   a = largest(k.uu) * p_.inv_mass[p];
          double         t = k.tt_diagonal * p_.inv_inertia[p];
          if constexpr (dim == 3)
            t = largest(k.tt) * p_.inv_inertia[p];
          const double B2 = k.coupling.squaredNorm() * p_.inv_mass[p] * p_.inv_inertia[p];
          const double w2 = 0.5 * (a + t) + std::sqrt(0.25 * (a - t) * (a - t) + B2);
          const double c  = 0.5 * k.dashpots.trace() * p_.inv_mass[p];
          if (w2 > 0.0)
            bound.emplace_back(2.0 / (std::sqrt(w2 + c * c) + c), static_cast<uint32_t>(p));
        }
    std::sort(bound.begin(), bound.end());
    double critical = std::numeric_limits<double>::infinity();
    for (const auto &[lower, p] : bound)
      {
        if (lower >= critical)
          break;
        Eigen::SelfAdjointEigenSolver<Block> eig;
        if constexpr (nd == 3)
          eig.computeDirect(block_of(p));
        else
          eig.compute(block_of(p));
        for (int m = 0; m < nd; ++m) // every mode of the particle, each with its own damping
          if (const double omega2 = eig.eigenvalues()[m]; omega2 > 0.0)
            {
              const Eigen::Matrix<double, dim, 1> v = eig.eigenvectors().col(m).template head<dim>();
              const double zeta = beta > 0.0 ? p_.inv_mass[p] * v.dot(K[p].dashpots * v) / (2.0 * std::sqrt(omega2)) : 0.0;
              critical = std::min(critical, central_difference_limit(omega2, zeta));
            }
      }
    return critical;
  }

  template <int dim, class Law>
  void DemSystem<dim, Law>::compute_forces()
  {
    if (forces_current_) // histories are incremental: one force pass per configuration
      return;
    with_features(Law::has_tangential(law_), Law::has_rolling(law_), integration_.track_energy,
                  integration_.kinetic_stress, [&](auto features) { contact_pass<decltype(features)>(); });
    forces_current_ = true;
  }

  /// The force pass's view of the system and its sums, and one chunk of the Verlet rows with its
  /// touching contacts in lanes (structure of arrays): the law's loop over them runs in SIMD lanes when
  /// the law is branch-free (the parts in contact_law.h are).
  template <int dim, class Law>
  template <class F>
  struct DemSystem<dim, Law>::ContactChunk
  {
    static constexpr std::size_t block = rows_per_chunk;
    static constexpr int         hw    = sizeof(History) / sizeof(double);
    static_assert(sizeof(History) == hw * sizeof(double), "a contact history must be made of doubles");

    // the pass: read-only inputs
    std::array<Vec<dim>, ImageCode<dim>::n_codes> offsets;
    Rot<dim>        w_cell;
    double          Lc[dim][dim]; ///< L in components: Eigen's expression templates on 3-vectors cost here
                                  ///< about twice the instructions of the arithmetic (measured with callgrind)
    const Body     *body;
    const Rot<dim> *spins;
    Accumulator    *acc;
    const uint32_t *ci, *cj;
    const uint8_t  *image;
    History        *history;
    History         zero;
    Rot<dim>       *rolling;
    double          dt;
    std::size_t     n_pairs;
    bool            viscous; ///< the law has a dashpot: its part of the stress is summed too
    // the pass: sums
    double             sigma[dim][dim] = {}, sigma_viscous[dim][dim] = {};
    ContactDissipation dissipation;
    std::size_t        n_touch = 0, n_slide = 0;
    // the chunk
    std::size_t nb = 0, n_apart = 0;
    uint32_t    touching[block], apart[block];
    Vec<dim>    branch[block];
    double      arm_i[block], arm_j[block], distance[block], inv_distance[block];
    struct alignas(64) Lanes
    {
      double n[dim][block], v[dim][block], overlap[block], inv_mass_sum[block], radius_product[block], radius_sum[block];
      double omega_i[n_rot][block], omega_j[n_rot][block];
      double history[hw][block], moment[n_rot][block];
      double f[dim][block], couple[n_rot][block], dashpot[block], friction[block], rolling[block], fn_viscous[block];
      uint8_t sliding[block];
    } lanes;
  };

  template <int dim, class Law>
  template <class F>
  void DemSystem<dim, Law>::contact_pass()
  {
    const std::size_t n = p_.size();
    // the packed line of what the pass reads per particle (one cache line in 3D, kept current by the
    // integration) and one accumulator line per particle: a contact touches 2-3 lines of particle j
    // instead of 7 arrays
    if (packed_behind_)
      refresh_packed();
    if (!zero_plan_current_)
      plan_zeroing();
    const Rot<dim> w_cell = spin(L_);
    if constexpr (F::rotation)
      if (!spins_current_ || !(spins_cell_ == w_cell)) // else the integration wrote them
        {
          spins_.resize(n);
          for (std::size_t i = 0; i < n; ++i)
            spins_[i] = p_.omega[i] + w_cell;
          spins_current_ = true, spins_cell_ = w_cell;
        }
    ContactChunk<F> chunk;
    chunk.offsets = cell_.image_offsets();
    chunk.w_cell  = w_cell;
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b)
        chunk.Lc[a][b] = L_(a, b);
    chunk.body    = bodies_.data();
    chunk.spins   = spins_.data();
    chunk.acc     = accumulators_.data();
    chunk.ci      = pairs_.i.data();
    chunk.cj      = pairs_.j.data();
    chunk.image   = pairs_.image.data();
    chunk.history = history_.data();
    chunk.zero    = zero_history<History>();
    chunk.rolling = F::rolling ? rolling_moment_.data() : nullptr;
    chunk.dt      = integration_.time_step;
    chunk.n_pairs = pairs_.size();
    chunk.viscous = law_.damping_ratio > 0;
    // The rows are taken in chunks so that the particles a chunk reads are still in L1/L2 for its force
    // pass (one sweep over the particle data per step instead of two). Short loops with independent
    // iterations overlap in the out-of-order core; one long loop body was latency bound.
    for (std::size_t r0 = 0; r0 < chunk.n_pairs; r0 += ContactChunk<F>::block)
      {
        find_touching(chunk, r0);
        gather_contacts(chunk);
        apply_law(chunk);
        accumulate(chunk);
      }
    particles_behind_ = true; // p_.force and p_.torque follow from the accumulators on demand
    Mat<dim> sigma_sum;
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b)
        sigma_sum(a, b) = chunk.sigma[a][b];
    stress_contact_ = sigma_sum / rve_volume();
    if (chunk.viscous)
      {
        for (int a = 0; a < dim; ++a)
          for (int b = 0; b < dim; ++b)
            sigma_sum(a, b) = chunk.sigma_viscous[a][b];
        stress_viscous_ = sigma_sum / rve_volume();
      }
    else
      stress_viscous_.setZero();
    n_touching_     = chunk.n_touch;
    n_sliding_      = chunk.n_slide;
    if constexpr (F::energy)
      {
        energy_.friction += chunk.dissipation.friction;
        energy_.dashpot += chunk.dissipation.dashpot;
        energy_.rolling += chunk.dissipation.rolling;
      }
  }

  // Pass 1 over a chunk, branch-free: the accumulators its rows name first are zeroed, and which rows
  // touch (a third of the Verlet rows do not, in an order the branch predictor cannot learn); the
  // history of a row that does not touch is reset (contact lost). Then |l| and 1/|l| of the touching.
  template <int dim, class Law>
  template <class F>
  [[gnu::always_inline]] inline void DemSystem<dim, Law>::find_touching(ContactChunk<F> &chunk, std::size_t r0) const
  {
    constexpr std::size_t prefetch_distance = 256;
    const std::size_t     n_pairs = chunk.n_pairs, r_end = std::min(n_pairs, r0 + ContactChunk<F>::block);
    const Body *const     body = chunk.body;
    const uint32_t *const ci = chunk.ci, *const cj = chunk.cj;
    const uint8_t *const  image = chunk.image;
    Accumulator *const    acc     = chunk.acc;
    const Rot<dim> *const spins   = chunk.spins;
    History *const        history = chunk.history;
    Rot<dim> *const       rolling = chunk.rolling;
    const History         zero    = chunk.zero;
    Vec<dim> *const       branch  = chunk.branch;
    double *const         distance = chunk.distance;
    uint32_t *const       touching = chunk.touching, *const apart = chunk.apart;
    for (uint32_t z = zero_start_[r0 / ContactChunk<F>::block]; z < zero_start_[r0 / ContactChunk<F>::block + 1]; ++z)
      acc[zero_order_[z]] = Accumulator{};
    std::size_t n_candidates = 0, n_apart = 0;
    for (std::size_t c = r0; c < r_end; ++c)
      {
        // the first touch of a particle in a step is mostly as j, scattered: request it 256 rows ahead
        const std::size_t ahead = std::min(c + prefetch_distance, n_pairs - 1);
        __builtin_prefetch(&body[cj[ahead]]);
        __builtin_prefetch(&acc[cj[ahead]], 1);
        if constexpr (F::rotation)
          __builtin_prefetch(&spins[cj[ahead]]);
        const uint32_t i = ci[c], j = cj[c];
        const double *xi = body[i].x, *xj = body[j].x, *off = chunk.offsets[image[c]].data();
        // branch vector and |l|^2 kept in the next free slot; a row that does not touch leaves it free
        Vec<dim> &l  = branch[n_candidates];
        double    d2 = 0.0;
        for (int k = 0; k < dim; ++k)
          {
            l[k] = xj[k] - xi[k] + off[k];
            d2 += l[k] * l[k];
          }
        distance[n_candidates] = d2;
        const double sumr    = body[i].radius + body[j].radius;
        const bool   touches = d2 < sumr * sumr;
        touching[n_candidates] = static_cast<uint32_t>(c);
        apart[n_apart]         = static_cast<uint32_t>(c);
        n_candidates += touches;
        n_apart += !touches;
      }
    for (std::size_t a = 0; a < n_apart; ++a) // unconditional stores: a branch here was mispredicted
      history[apart[a]] = zero;
    if constexpr (F::rolling)
      for (std::size_t a = 0; a < n_apart; ++a)
        rolling[apart[a]] = RotationTraits<dim>::zero();
    chunk.n_touch += n_candidates;
    chunk.nb      = n_candidates;
    chunk.n_apart = n_apart;
    for (std::size_t b = 0; b < n_candidates; ++b) // a loop of its own: square roots and divisions in SIMD lanes
      {
        distance[b]           = std::sqrt(distance[b]);
        chunk.inv_distance[b] = 1.0 / distance[b];
      }
  }

  // The geometry of the touching contacts of a chunk into the lanes: normal, overlap, relative velocity
  // at the contact point, spins, effective radius and mass, and the contact's history.
  template <int dim, class Law>
  template <class F>
  [[gnu::always_inline]] inline void DemSystem<dim, Law>::gather_contacts(ContactChunk<F> &chunk) const
  {
    auto                 &lanes = chunk.lanes;
    constexpr int         hw    = ContactChunk<F>::hw;
    const std::size_t     nb    = chunk.nb;
    const Body *const     body  = chunk.body;
    const Rot<dim> *const spins = chunk.spins;
    const uint32_t *const ci = chunk.ci, *const cj = chunk.cj;
    const History *const  history = chunk.history;
    const Rot<dim> *const rolling = chunk.rolling;
    double                Lc[dim][dim];
    std::memcpy(Lc, chunk.Lc, sizeof Lc);
    for (std::size_t b = 0; b < nb; ++b)
      {
        const std::size_t c = chunk.touching[b];
        const uint32_t    i = ci[c], j = cj[c];
        const Body   &bi = body[i], &bj = body[j];
        const Vec<dim> &l = chunk.branch[b];
        const double    sumr = bi.radius + bj.radius;
        const double    inv_dist = chunk.inv_distance[b];
        const double    overlap  = sumr - chunk.distance[b];
        lanes.overlap[b]         = overlap;
        // relative velocity: fluctuations plus the affine part L l (DESIGN.md, micro/)
        const double *vi = bi.v, *vj = bj.v;
        double        n[dim], v_rel[dim];
        for (int a = 0; a < dim; ++a)
          {
            n[a]      = l[a] * inv_dist;
            double Ll = 0.0;
            for (int k = 0; k < dim; ++k)
              Ll += Lc[a][k] * l[k];
            v_rel[a] = vj[a] - vi[a] + Ll;
          }
        // contact-point arms a_i + a_j = |l|: a rigid rotation of the pair gives no relative motion,
        // omega_j x (-a_j n) - omega_i x (a_i n) = -(a_i omega_i + a_j omega_j) x n
        const double a_i = bi.radius - 0.5 * overlap, a_j = bj.radius - 0.5 * overlap;
        chunk.arm_i[b] = a_i, chunk.arm_j[b] = a_j;
        if constexpr (F::rotation)
          {
            const Rot<dim> &omega_i = spins[i], &omega_j = spins[j];
            if constexpr (dim == 3)
              {
                const double wx = a_i * omega_i[0] + a_j * omega_j[0];
                const double wy = a_i * omega_i[1] + a_j * omega_j[1];
                const double wz = a_i * omega_i[2] + a_j * omega_j[2];
                v_rel[0] -= wy * n[2] - wz * n[1];
                v_rel[1] -= wz * n[0] - wx * n[2];
                v_rel[2] -= wx * n[1] - wy * n[0];
              }
            else
              {
                const double w = a_i * omega_i + a_j * omega_j;
                v_rel[0] += w * n[1];
                v_rel[1] -= w * n[0];
              }
            for (int k = 0; k < n_rot; ++k)
              {
                lanes.omega_i[k][b] = rot_component(omega_i, k);
                lanes.omega_j[k][b] = rot_component(omega_j, k);
              }
          }
        for (int k = 0; k < dim; ++k)
          lanes.n[k][b] = n[k], lanes.v[k][b] = v_rel[k];
        // r_eff and m_eff are divided in the law's SIMD loop
        if constexpr (Law::uses_effective_radius || F::rolling)
          lanes.radius_product[b] = bi.radius * bj.radius, lanes.radius_sum[b] = sumr;
        lanes.inv_mass_sum[b] = bi.inv_mass + bj.inv_mass;
        // the contact's history (and rolling moment) into the lanes
        double h[hw];
        std::memcpy(h, static_cast<const void *>(&history[c]), sizeof(History));
        for (int k = 0; k < hw; ++k)
          lanes.history[k][b] = h[k];
        if constexpr (F::rolling)
          for (int k = 0; k < n_rot; ++k)
            lanes.moment[k][b] = rot_component(rolling[c], k);
      }
  }

  // The contact law over the lanes (no branch: SIMD), then the histories back and the dissipation summed in
  // contact order.
  template <int dim, class Law>
  template <class F>
  [[gnu::always_inline]] inline void DemSystem<dim, Law>::apply_law(ContactChunk<F> &chunk) const
  {
    auto             &lanes = chunk.lanes;
    constexpr int     hw    = ContactChunk<F>::hw;
    const std::size_t nb    = chunk.nb;
    const double      dt    = chunk.dt;
    const auto law_over_lanes = [&](auto features) {
      using G = decltype(features);
#pragma GCC ivdep
      for (std::size_t b = 0; b < nb; ++b)
        {
          ContactGeometry<dim> g;
          for (int k = 0; k < dim; ++k)
            g.n[k] = lanes.n[k][b], g.v_rel[k] = lanes.v[k][b];
          g.overlap = lanes.overlap[b];
          if constexpr (F::rotation)
            for (int k = 0; k < n_rot; ++k)
              {
                rot_component(g.omega_i, k) = lanes.omega_i[k][b];
                rot_component(g.omega_j, k) = lanes.omega_j[k][b];
              }
          else
            g.omega_i = g.omega_j = chunk.w_cell;
          if constexpr (Law::uses_effective_radius || F::rolling) // a division per contact otherwise
            g.r_eff = lanes.radius_product[b] / lanes.radius_sum[b];
          else
            g.r_eff = 0.0;
          g.m_eff = 1.0 / lanes.inv_mass_sum[b];
          double h_in[hw];
          for (int k = 0; k < hw; ++k)
            h_in[k] = lanes.history[k][b];
          History h;
          std::memcpy(static_cast<void *>(&h), h_in, sizeof(History));
          Rot<dim> moment = RotationTraits<dim>::zero();
          if constexpr (F::rolling)
            for (int k = 0; k < n_rot; ++k)
              rot_component(moment, k) = lanes.moment[k][b];
          ContactDissipation      d;
          const ContactForce<dim> out = Law::template compute<dim, G>(g, law_, h, moment, dt, &d);
          double                  h_out[hw];
          std::memcpy(h_out, static_cast<const void *>(&h), sizeof(History));
          for (int k = 0; k < hw; ++k)
            lanes.history[k][b] = h_out[k];
          for (int k = 0; k < dim; ++k)
            lanes.f[k][b] = out.f[k];
          if constexpr (F::rolling)
            for (int k = 0; k < n_rot; ++k)
              lanes.moment[k][b] = rot_component(moment, k), lanes.couple[k][b] = rot_component(out.couple, k);
          if constexpr (F::energy)
            lanes.dashpot[b] = d.dashpot, lanes.friction[b] = d.friction, lanes.rolling[b] = d.rolling;
          lanes.sliding[b]    = out.sliding;
          lanes.fn_viscous[b] = out.fn_viscous;
        }
    };
    law_over_lanes(F{});
    History *const     history     = chunk.history;
    Rot<dim> *const    rolling     = chunk.rolling;
    ContactDissipation dissipation = chunk.dissipation;
    std::size_t        n_slide     = chunk.n_slide;
    for (std::size_t b = 0; b < nb; ++b)
      {
        const std::size_t c = chunk.touching[b];
        double            h[hw];
        for (int k = 0; k < hw; ++k)
          h[k] = lanes.history[k][b];
        std::memcpy(static_cast<void *>(&history[c]), h, sizeof(History));
        if constexpr (F::rolling)
          for (int k = 0; k < n_rot; ++k)
            rot_component(rolling[c], k) = lanes.moment[k][b];
        if constexpr (F::energy)
          {
            dissipation.dashpot += lanes.dashpot[b];
            dissipation.friction += lanes.friction[b];
            dissipation.rolling += lanes.rolling[b];
          }
        n_slide += lanes.sliding[b];
      }
    chunk.dissipation = dissipation;
    chunk.n_slide     = n_slide;
  }

  // The contact forces and torques onto both particles' accumulators, and the contact stress.
  template <int dim, class Law>
  template <class F>
  [[gnu::always_inline]] inline void DemSystem<dim, Law>::accumulate(ContactChunk<F> &chunk) const
  {
    const auto           &lanes = chunk.lanes;
    Accumulator *const    acc   = chunk.acc;
    const std::size_t     nb    = chunk.nb;
    const uint32_t *const ci = chunk.ci, *const cj = chunk.cj;
    double                sigma[dim][dim];
    std::memcpy(sigma, chunk.sigma, sizeof sigma);
    for (std::size_t b = 0; b < nb; ++b)
      {
        const std::size_t c = chunk.touching[b];
        const uint32_t    i = ci[c], j = cj[c];
        const Vec<dim>   &l = chunk.branch[b];
        double            f[dim], n[dim];
        for (int k = 0; k < dim; ++k)
          f[k] = lanes.f[k][b], n[k] = lanes.n[k][b];
        double *fi = acc[i].f, *fj = acc[j].f;
        for (int k = 0; k < dim; ++k)
          {
            fj[k] += f[k];
            fi[k] -= f[k];
          }
        if constexpr (F::rotation)
          {
            const double a_i = chunk.arm_i[b], a_j = chunk.arm_j[b];
            if constexpr (dim == 3) // torque of f about the contact per unit arm: n x f
              {
                const double tx = n[1] * f[2] - n[2] * f[1];
                const double ty = n[2] * f[0] - n[0] * f[2];
                const double tz = n[0] * f[1] - n[1] * f[0];
                double *ti = acc[i].t, *tj = acc[j].t;
                ti[0] -= a_i * tx, ti[1] -= a_i * ty, ti[2] -= a_i * tz;
                tj[0] -= a_j * tx, tj[1] -= a_j * ty, tj[2] -= a_j * tz;
              }
            else
              {
                const double tq = n[0] * f[1] - n[1] * f[0];
                acc[i].t[0] -= a_i * tq;
                acc[j].t[0] -= a_j * tq;
              }
            if constexpr (F::rolling)
              for (int k = 0; k < n_rot; ++k)
                {
                  acc[j].t[k] += lanes.couple[k][b];
                  acc[i].t[k] -= lanes.couple[k][b];
                }
          }
        // Love-Weber stress, tension positive: sigma = -(1/V) sum_c f_c (x) l_c with f_c the force
        // on j and l_c = x_j - x_i (lecture week 7; paper eq. 11)
        for (int a = 0; a < dim; ++a)
          for (int k = 0; k < dim; ++k)
            sigma[a][k] -= f[a] * l[k];
      }
    std::memcpy(chunk.sigma, sigma, sizeof sigma);
    if (chunk.viscous) // the dashpot's part, fn_viscous n on j: -(1/V) sum fn_viscous |l| n (x) n
      {
        // in four interleaved partial sums (SIMD lanes; one sum per component was latency bound: +10 %
        // on the damped standard shear), combined in a fixed order
        constexpr int u = 4;
        double        part[dim][dim][u] = {};
        std::size_t   b = 0;
        for (; b + u <= nb; b += u)
          for (int a = 0; a < dim; ++a)
            for (int k = a; k < dim; ++k)
              for (int q = 0; q < u; ++q)
                part[a][k][q] += lanes.fn_viscous[b + q] * chunk.distance[b + q] * lanes.n[a][b + q] * lanes.n[k][b + q];
        for (; b < nb; ++b)
          for (int a = 0; a < dim; ++a)
            for (int k = a; k < dim; ++k)
              part[a][k][0] += lanes.fn_viscous[b] * chunk.distance[b] * lanes.n[a][b] * lanes.n[k][b];
        for (int a = 0; a < dim; ++a)
          for (int k = a; k < dim; ++k)
            {
              chunk.sigma_viscous[a][k] -= (part[a][k][0] + part[a][k][1]) + (part[a][k][2] + part[a][k][3]);
              chunk.sigma_viscous[k][a] = chunk.sigma_viscous[a][k];
            }
      }
  }

  template <int dim, class Law>
  void DemSystem<dim, Law>::sync_particles() const
  {
    if (!particles_behind_)
      return;
    for (std::size_t i = 0; i < p_.size(); ++i)
      {
        const Body        &b = bodies_[i];
        const Accumulator &a = accumulators_[i];
        for (int k = 0; k < dim; ++k)
          p_.x[i][k] = b.x[k], p_.v[i][k] = b.v[k], p_.force[i][k] = a.f[k];
        for (int k = 0; k < n_rot; ++k)
          rot_component(p_.torque[i], k) = a.t[k];
      }
    particles_behind_ = false;
  }

  template <int dim, class Law>
  void DemSystem<dim, Law>::refresh_packed()
  {
    sync_particles(); // p_ first takes whatever the packed copies hold newer
    const std::size_t n = p_.size();
    bodies_.resize(n);
    accumulators_.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      {
        Body        &b = bodies_[i];
        Accumulator &a = accumulators_[i];
        for (int k = 0; k < dim; ++k)
          b.x[k] = p_.x[i][k], b.v[k] = p_.v[i][k], a.f[k] = p_.force[i][k];
        for (int k = 0; k < n_rot; ++k)
          a.t[k] = rot_component(p_.torque[i], k);
        b.radius = p_.radius[i], b.inv_mass = p_.inv_mass[i];
      }
    packed_behind_     = false;
    spins_current_     = false; // p_.omega may have been written too
    zero_plan_current_ = false; // and p_.force of a particle no row names
  }

  template <int dim, class Law>
  void DemSystem<dim, Law>::plan_zeroing()
  {
    const std::size_t  n = p_.size(), n_pairs = pairs_.size();
    const std::size_t  n_chunks = (n_pairs + rows_per_chunk - 1) / rows_per_chunk;
    constexpr uint32_t none     = std::numeric_limits<uint32_t>::max();
    std::vector<uint32_t> chunk_of(n, none);
    for (std::size_t c = 0; c < n_pairs; ++c)
      for (const uint32_t k : {pairs_.i[c], pairs_.j[c]})
        if (chunk_of[k] == none)
          chunk_of[k] = static_cast<uint32_t>(c / rows_per_chunk);
    zero_start_.assign(n_chunks + 1, 0);
    for (std::size_t k = 0; k < n; ++k)
      if (chunk_of[k] != none)
        ++zero_start_[chunk_of[k] + 1];
      else
        accumulators_[k] = Accumulator{}; // no row adds to it: zero once
    for (std::size_t c = 0; c < n_chunks; ++c)
      zero_start_[c + 1] += zero_start_[c];
    zero_order_.resize(zero_start_[n_chunks]);
    std::vector<uint32_t> next(zero_start_.begin(), zero_start_.end() - 1);
    for (std::size_t k = 0; k < n; ++k)
      if (chunk_of[k] != none)
        zero_order_[next[chunk_of[k]]++] = static_cast<uint32_t>(k);
    zero_plan_current_ = true;
  }

  template <int dim, class Law>
  void DemSystem<dim, Law>::advance(const Mat<dim> &H_next)
  {
    if (!energy_started_) // velocities may have been set since construction or reset
      {
        const double e = elastic_energy() + kinetic_energy();
        energy_         = EnergyBalance{};
        energy_.initial = e;
        energy_started_ = true;
      }
    if (!forces_current_)
      compute_forces();
    with_features(Law::has_tangential(law_), Law::has_rolling(law_), integration_.track_energy,
                  integration_.kinetic_stress, [&](auto features) { integrate<decltype(features)>(H_next); });
    forces_current_ = false;
    if (needs_refilter(cell_.matrix()))
      {
        if (needs_search(cell_.matrix()))
          rebuild_neighbor_list();
        else
          refilter_verlet_list();
        check_running_time_step();
      }
  }

  // The check as the network changes (issue 29): compaction stiffens Hertz contacts and adds contacts,
  // so the limit of the built state does not hold for the whole run. At the first new Verlet list
  // 1000 steps or more after the last check (2 % of a shear's time, fe2dem-bench-dem), a time step above
  // the network's estimate itself (no safety factor: the estimate sits below the runs' limit,
  // doc/results/2026-12-24-time-step.md) stops the run before it goes unstable.
  template <int dim, class Law>
  void DemSystem<dim, Law>::check_running_time_step()
  {
    if (time_step_unchecked_ || steps_ < last_running_check_ + running_check_interval)
      return;
    last_running_check_ = steps_;
    const double critical = network_critical_time_step();
    if (integration_.time_step > critical)
      {
        const Diagnostics<dim> d = diagnostics();
        std::ostringstream     msg;
        msg << "the contact network has become too stiff for 'time step' = " << integration_.time_step
            << " s: its critical time step estimate is " << critical << " s at step " << steps_ << " (t = " << time_
            << " s, " << d.n_contacts << " contacts, largest overlap " << d.max_overlap_ratio
            << " of r*); lower 'time step' below " << integration_.time_step_safety * critical << " s";
        throw SimulationError(msg.str());
      }
  }

  template <int dim, class Law>
  template <class F>
  void DemSystem<dim, Law>::integrate(const Mat<dim> &H_next)
  {
    const double   dt       = integration_.time_step;
    const Mat<dim> H_now    = cell_.matrix();
    const Mat<dim> H_mid    = 0.5 * (H_now + H_next);
    const Mat<dim> H_mid_inv = H_mid.inverse();
    // velocity gradient of the step: H_{n+1} = H_n + dt L H_{n+1/2} (lecture: a' = (I + eps_dot dt) a)
    const Mat<dim> L_new    = (H_next - H_now) * H_mid_inv / dt;
    const double   alpha    = integration_.local_damping;
    const bool     damped   = alpha > 0.0;
    const Rot<dim> w_cell_next = spin(L_new); // the next force pass reads omega~ + cell spin
    // The fluctuations turn with the cell's spin (v~' = W v~ besides the forces; spins as well in 3D), so
    // that a rigidly rotated cell carries a moving packing as it carries one at rest (issue 27): the
    // velocities are kept in the frame of the configuration the next force pass sees, v~ R v~ with R the
    // step's rotation, the position update takes them half-way (R_half). Nothing changes without spin.
    const bool     co_rotate = !(w_cell_next == RotationTraits<dim>::zero());
    const Mat<dim> R_step    = co_rotate ? cayley_rotation(w_cell_next, dt) : Mat<dim>(Mat<dim>::Identity());
    const Mat<dim> R_half    = co_rotate ? cayley_rotation(w_cell_next, 0.5 * dt) : Mat<dim>(Mat<dim>::Identity());
    const Mat<dim> to_s_half = H_mid_inv * R_half; // ds = dt H_mid^-1 R_half v~
    // Cundall's damping acts per component: in the axes of the cell turned by the rotation R of the polar
    // decomposition F = R U of its deformation, so that it is objective (issue 27); R = I, and the
    // global axes, for a symmetric F (to round-off: F = H H0^-1 of a symmetric path is not exactly one)
    const Mat<dim> &F_now         = cell_.deformation();
    const bool      turned_damping =
      damped && (F_now - F_now.transpose()).cwiseAbs().maxCoeff() > 1e-12 * F_now.cwiseAbs().maxCoeff();
    Mat<dim>       R_damping      = Mat<dim>::Identity();
    if (turned_damping)
      {
        const Eigen::JacobiSVD<Mat<dim>> svd(F_now, Eigen::ComputeFullU | Eigen::ComputeFullV);
        R_damping = svd.matrixU() * svd.matrixV().transpose();
      }
    if (packed_behind_) // particles() was written since the force pass
      refresh_packed();
    const std::size_t n = p_.size();
    if constexpr (F::rotation)
      spins_.resize(n);
    double            ke = 0.0, local_dissipation = 0.0, max_d2 = 0.0;
    Mat<dim>          kinetic  = Mat<dim>::Zero();
    Vec<dim>          momentum = Vec<dim>::Zero();
    double            total_mass = 0.0;
    for (std::size_t i = 0; i < n; ++i)
      {
        Body              &b = bodies_[i];
        const Accumulator &a = accumulators_[i];
        Vec<dim>           f_contact, v_old;
        for (int k = 0; k < dim; ++k)
          f_contact[k] = a.f[k], v_old[k] = b.v[k];
        Vec<dim> f = f_contact;
        if (turned_damping)
          {
            Vec<dim> f_turned = R_damping.transpose() * f;
            damp(f_turned, Vec<dim>(R_damping.transpose() * v_old), alpha);
            f = R_damping * f_turned;
          }
        else if (damped) // Cundall's local non-viscous damping (Cundall, 1987; PFC manual): f -= alpha |f| sgn(v)
          damp(f, v_old, alpha);
        Vec<dim> v_new = v_old + (dt * b.inv_mass) * f;
        if constexpr (F::energy)
          if (damped)
            local_dissipation -= (f - f_contact).dot(0.5 * (v_old + v_new)) * dt;
        if (co_rotate)
          p_.s[i] += dt * (to_s_half * v_new), v_new = R_step * v_new;
        else
          p_.s[i] += dt * (H_mid_inv * v_new); // s' = H^{-1} v~ (x = H s, x' = L x + v~)
        const Vec<dim> x_new = H_next * p_.s[i];
        for (int k = 0; k < dim; ++k)
          b.v[k] = v_new[k], b.x[k] = x_new[k];
        const Vec<dim> d = H_next * (p_.s[i] - s_ref_[i]);
        max_d2           = std::max(max_d2, d.squaredNorm());
        ke += 0.5 * p_.mass[i] * v_new.squaredNorm();
        if constexpr (F::rotation)
          {
            Rot<dim> t_contact;
            for (int k = 0; k < n_rot; ++k)
              rot_component(t_contact, k) = a.t[k];
            Rot<dim> t     = t_contact;
            const Rot<dim> w_old = p_.omega[i];
            if constexpr (dim == 3)
              if (turned_damping)
                {
                  Rot<dim> t_turned = R_damping.transpose() * t;
                  damp(t_turned, Rot<dim>(R_damping.transpose() * w_old), alpha);
                  t = R_damping * t_turned;
                }
            if (damped && !(dim == 3 && turned_damping))
              damp(t, w_old, alpha);
            Rot<dim> w_new = w_old + (dt * p_.inv_inertia[i]) * t;
            if constexpr (F::energy)
              if (damped)
                local_dissipation -= dot_rot(t - t_contact, 0.5 * (w_old + w_new)) * dt;
            if constexpr (dim == 3)
              if (co_rotate)
                w_new = R_step * w_new;
            p_.omega[i] = w_new;
            spins_[i]   = w_new + w_cell_next;
            ke += 0.5 / p_.inv_inertia[i] * squared_norm(w_new);
          }
        if constexpr (F::kinetic_stress)
          {
            kinetic.noalias() += p_.mass[i] * v_new * v_new.transpose();
            momentum += p_.mass[i] * v_new;
            total_mass += p_.mass[i];
          }
      }
    // boundary work of the step: V sigma : L dt (tension-positive sigma; sum_c f_c . (L l_c) = -V sigma : L)
    energy_.boundary_work += rve_volume() * (stress_contact_.cwiseProduct(L_new)).sum() * dt;
    cell_.set_matrix(H_next);
    L_                   = L_new;
    max_displacement_sq_ = max_d2;
    kinetic_energy_      = ke;
    particles_behind_    = true; // p_.x and p_.v follow from the packed lines on demand
    spins_current_       = F::rotation;
    spins_cell_          = w_cell_next;
    if constexpr (F::energy)
      energy_.local_damping += local_dissipation;
    if constexpr (F::kinetic_stress)
      // dynamic average stress (lecture week 7): -(1/V) sum m (v - <v>) (x) (v - <v>), tension positive
      stress_kinetic_ = -(kinetic - momentum * momentum.transpose() / total_mass) / rve_volume();
    time_ += dt;
    ++steps_;
    check_finite_and_bounded();
  }

  template <int dim, class Law>
  void DemSystem<dim, Law>::check_finite_and_bounded() const
  {
    if (!std::isfinite(kinetic_energy_))
      {
        sync_particles();
        for (std::size_t i = 0; i < p_.size(); ++i)
          if (!p_.v[i].allFinite() || !p_.x[i].allFinite() || !std::isfinite(squared_norm(p_.omega[i])))
            {
              std::ostringstream msg;
              msg << "step " << steps_ << ": particle " << p_.id[i] << " has a non-finite state (velocity "
                  << p_.v[i].transpose() << ", position " << p_.x[i].transpose()
                  << "); the time step is probably too large for the contact stiffness";
              throw SimulationError(msg.str());
            }
        throw SimulationError("step " + std::to_string(steps_) + ": non-finite kinetic energy");
      }
    const double supplied = energy_.initial + std::abs(energy_.boundary_work);
    if (kinetic_energy_ > integration_.runaway_factor * supplied && kinetic_energy_ > 0.0)
      {
        sync_particles();
        std::size_t fastest = 0;
        for (std::size_t i = 1; i < p_.size(); ++i)
          if (p_.v[i].squaredNorm() * p_.mass[i] > p_.v[fastest].squaredNorm() * p_.mass[fastest])
            fastest = i;
        std::ostringstream msg;
        msg << "step " << steps_ << ": runaway kinetic energy " << kinetic_energy_ << " J, more than "
            << integration_.runaway_factor << " times the energy supplied (" << supplied
            << " J); fastest particle " << p_.id[fastest] << " at speed " << p_.v[fastest].norm()
            << " m/s. The time step is probably above the stable one";
        throw SimulationError(msg.str());
      }
  }

  // Verlet-list validity: a pair outside the list had |l_ref| >= r_i + r_j + skin; with
  // l = (I + E) l_ref + H (ds_j - ds_i), E = H H_ref^{-1} - I, its distance stays above r_i + r_j while
  // 2 max|H ds| + |E| (2 r_max + skin) < skin (|E| the Frobenius norm bounds the spectral norm).
  // How far a pair may have come since a list was made, for a list within r_i + r_j + skin:
  // 2 max|H ds| + |E| (2 r_max + skin).
  template <int dim, class Law>
  double DemSystem<dim, Law>::approach_bound(double max_d2, const Mat<dim> &H, const Mat<dim> &H_then,
                                             double skin) const
  {
    const double strain = (H * H_then.inverse() - Mat<dim>::Identity()).norm();
    return 2.0 * std::sqrt(max_d2) + strain * (2.0 * max_radius_ + skin);
  }

  template <int dim, class Law>
  bool DemSystem<dim, Law>::needs_refilter(const Mat<dim> &H) const
  {
    return approach_bound(max_displacement_sq_, H, H_ref_, skin_) >= skin_;
  }

  // The same bound for the search: a pair outside it had |l| >= r_i + r_j + search skin at the search;
  // it is still beyond r_i + r_j + skin (so that a refilter finds every pair the Verlet list needs) while
  // 2 max|H ds| + |E_search| (2 r_max + search skin) < search skin - skin, ds the motion since the search.
  template <int dim, class Law>
  bool DemSystem<dim, Law>::needs_search(const Mat<dim> &H) const
  {
    double max_d2 = 0.0;
    for (std::size_t i = 0; i < p_.size(); ++i)
      max_d2 = std::max(max_d2, (H * (p_.s[i] - s_search_ref_[i])).squaredNorm());
    return approach_bound(max_d2, H, H_search_ref_, search_skin_) >= search_skin_ - skin_;
  }

  template <int dim, class Law>
  PairList DemSystem<dim, Law>::within_verlet_skin(const PairList &rows) const
  {
    const auto offsets = cell_.image_offsets();
    PairList   kept;
    for (std::size_t c = 0; c < rows.size(); ++c)
      {
        const uint32_t i = rows.i[c], j = rows.j[c];
        const double   reach = p_.radius[i] + p_.radius[j] + skin_;
        if ((p_.x[j] - p_.x[i] + offsets[rows.image[c]]).squaredNorm() < reach * reach)
          {
            kept.i.push_back(i);
            kept.j.push_back(j);
            kept.image.push_back(rows.image[c]);
          }
      }
    return kept;
  }

  template <int dim, class Law>
  bool DemSystem<dim, Law>::carries_state(std::size_t row) const
  {
    const History zero = zero_history<History>();
    return std::memcmp(static_cast<const void *>(&history_[row]), &zero, sizeof(History)) != 0 ||
           (!rolling_moment_.empty() && !(rolling_moment_[row] == RotationTraits<dim>::zero()));
  }

  template <int dim, class Law>
  void DemSystem<dim, Law>::carry_over(PairList &&fresh, const std::vector<CarriedRow> &old)
  {
    const bool            rolling = Law::has_rolling(law_);
    std::vector<History>  merged(fresh.size(), zero_history<History>());
    std::vector<Rot<dim>> merged_moment(rolling ? fresh.size() : 0, RotationTraits<dim>::zero());
    std::size_t           o = 0;
    for (std::size_t c = 0; c < fresh.size() && o < old.size(); ++c)
      {
        const auto key = std::make_tuple(fresh.i[c], fresh.j[c], fresh.image[c]);
        while (o < old.size() && std::make_tuple(old[o].i, old[o].j, old[o].image) < key)
          ++o;
        if (o < old.size() && std::make_tuple(old[o].i, old[o].j, old[o].image) == key)
          {
            merged[c] = history_[old[o].row];
            if (old[o].reversed)
              Law::reverse(merged[c]);
            if (rolling) // the couple on j; seen from the other particle it changes sign
              merged_moment[c] = old[o].reversed ? Rot<dim>(-rolling_moment_[old[o].row]) : rolling_moment_[old[o].row];
          }
      }
    pairs_          = std::move(fresh);
    history_        = std::move(merged);
    rolling_moment_ = std::move(merged_moment);
  }

  template <int dim, class Law>
  void DemSystem<dim, Law>::refilter_verlet_list()
  {
    sync_particles(); // p_.x from the packed lines, which stay current
    // both lists are subsequences of the search rows in their order: a row kept keeps its history, a
    // row dropped is apart by more than the skin (the next pass would reset its history), a new row was
    // outside the old list and so apart since the last refilter (zero history)
    std::vector<CarriedRow> old;
    for (std::size_t c = 0; c < pairs_.size(); ++c)
      if (carries_state(c))
        old.push_back({pairs_.i[c], pairs_.j[c], pairs_.image[c], static_cast<uint32_t>(c), false});
    carry_over(within_verlet_skin(search_pairs_), old);
    s_ref_               = p_.s;
    H_ref_               = cell_.matrix();
    max_displacement_sq_ = 0.0;
    zero_plan_current_   = false; // the plan names the rows' first particles
    ++n_refilters_;
  }

  template <int dim, class Law>
  void DemSystem<dim, Law>::rebuild_neighbor_list()
  {
    using IVec        = Eigen::Matrix<int, dim, 1>;
    const std::size_t n = p_.size();
    sync_particles(); // the permutation and the new positions are written to p_
    packed_behind_ = true;
    // 1. wrap reduced positions into [0,1); contacts keep their identity through the image shift
    std::vector<IVec> wrap(n);
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < dim; ++k)
        {
          double   &s = p_.s[i][k];
          const int w = static_cast<int>(std::floor(s));
          s -= w;
          wrap[i][k] = w;
          if (s >= 1.0) // round-off of s - floor(s)
            s -= 1.0, ++wrap[i][k];
        }
    // 2. spatial re-sort: memory order follows the linked-cell order. The search skin is the prm's, or
    // less where the cell is too thin for it (never below the Verlet skin: LinkedCells refuses that cell)
    const double r_min = *std::min_element(p_.radius.begin(), p_.radius.end());
    const double width = cell_.perpendicular_widths().minCoeff();
    search_skin_ = std::max(skin_, std::min(integration_.search_skin_ratio * r_min, width - 2.0 * max_radius_));
    const LinkedCells<dim> grid(cell_, 2.0 * max_radius_ + search_skin_);
    const std::vector<uint32_t> order = grid.spatial_order(p_.s);
    std::vector<uint32_t>       new_index(n);
    for (std::size_t k = 0; k < n; ++k)
      new_index[order[k]] = static_cast<uint32_t>(k);
    p_.permute(order);

    // 3. old rows re-keyed to the new indices and images, sorted
    if (Law::has_rolling(law_) && rolling_moment_.size() != pairs_.size()) // the first list
      rolling_moment_.assign(pairs_.size(), RotationTraits<dim>::zero());
    std::vector<CarriedRow> old;
    old.reserve(pairs_.size());
    for (std::size_t c = 0; c < pairs_.size(); ++c)
      {
        if (!carries_state(c))
          continue;
        const uint32_t i = pairs_.i[c], j = pairs_.j[c];
        IVec           shift = ImageCode<dim>::decode(pairs_.image[c]) + wrap[j] - wrap[i];
        uint32_t       a = new_index[i], b = new_index[j];
        const bool     reversed = a > b;
        if (reversed)
          std::swap(a, b), shift = -shift;
        if (!ImageCode<dim>::in_range(shift))
          continue;
        old.push_back({a, b, static_cast<uint8_t>(ImageCode<dim>::encode(shift)), static_cast<uint32_t>(c), reversed});
      }
    std::sort(old.begin(), old.end(), [](const CarriedRow &x, const CarriedRow &y) {
      return std::tie(x.i, x.j, x.image) < std::tie(y.i, y.j, y.image);
    });

    // 4. new search, the Verlet list from it, and the history merge (both sorted by (i, j, image))
    grid.build_pairs(cell_, p_.s, p_.radius, search_skin_, search_pairs_);
    for (std::size_t i = 0; i < n; ++i)
      p_.x[i] = cell_.matrix() * p_.s[i];
    carry_over(within_verlet_skin(search_pairs_), old);

    s_ref_               = p_.s;
    H_ref_               = cell_.matrix();
    s_search_ref_        = p_.s;
    H_search_ref_        = cell_.matrix();
    max_displacement_sq_ = 0.0;
    ++n_rebuilds_;
  }

  template <int dim, class Law>
  template <class Visitor>
  void DemSystem<dim, Law>::for_each_touching(Visitor &&visit) const
  {
    sync_particles();
    const auto offsets = cell_.image_offsets();
    for (std::size_t c = 0; c < pairs_.size(); ++c)
      {
        const uint32_t i = pairs_.i[c], j = pairs_.j[c];
        const Vec<dim> l    = p_.x[j] - p_.x[i] + offsets[pairs_.image[c]]; // branch vector
        const double   sumr = p_.radius[i] + p_.radius[j];
        const double   dist = l.norm();
        if (dist < sumr)
          visit(i, j, l, Vec<dim>(l / dist), sumr - dist, p_.radius[i] * p_.radius[j] / sumr);
      }
  }

  template <int dim, class Law>
  std::array<double, dim * dim * dim * dim> DemSystem<dim, Law>::affine_stiffness() const
  {
    std::array<double, dim * dim * dim * dim> C{};
    auto at = [](int i, int j, int k, int l) { return ((i * dim + j) * dim + k) * dim + l; };
    for_each_touching([&](uint32_t, uint32_t, const Vec<dim> &l, const Vec<dim> &n, double overlap, double r_eff) {
      const double   kn = Law::normal_stiffness(law_, r_eff, overlap);
      const double   kt = Law::has_tangential(law_) ? Law::tangential_stiffness(law_, r_eff, overlap) : 0.0;
      const Mat<dim> K  = kt * Mat<dim>::Identity() + (kn - kt) * n * n.transpose();
      for (int a = 0; a < dim; ++a)
        for (int b = 0; b < dim; ++b)
          for (int e = 0; e < dim; ++e)
            for (int f = 0; f < dim; ++f)
              C[at(a, b, e, f)] += K(a, e) * l[b] * l[f];
    });
    const double volume = rve_volume();
    std::array<double, dim * dim * dim * dim> sym{};
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b)
        for (int e = 0; e < dim; ++e)
          for (int f = 0; f < dim; ++f)
            sym[at(a, b, e, f)] =
              0.25 * (C[at(a, b, e, f)] + C[at(b, a, e, f)] + C[at(a, b, f, e)] + C[at(b, a, f, e)]) / volume;
    return sym;
  }

  template <int dim, class Law>
  Diagnostics<dim> DemSystem<dim, Law>::diagnostics() const
  {
    Diagnostics<dim> d;
    d.stress   = stress();
    d.pressure = -d.stress.trace() / dim;
    if (const double elastic = (stress_contact_ - stress_viscous_).norm(); elastic > 0)
      d.viscous_stress_ratio = stress_viscous_.norm() / elastic;
    d.fabric   = Mat<dim>::Zero();
    sync_particles();
    std::vector<unsigned>    count(p_.size(), 0);
    double                   sum_fn = 0.0;
    for_each_touching([&](uint32_t i, uint32_t j, const Vec<dim> &, const Vec<dim> &n, double overlap, double r_eff) {
      d.fabric.noalias() += n * n.transpose();
      ++count[i], ++count[j], ++d.n_contacts;
      d.max_overlap_ratio = std::max(d.max_overlap_ratio, overlap / r_eff);
      // contact force magnitude from the force each particle receives is not stored per contact;
      // the law's elastic normal force is the measure used for the unbalanced-force ratio
      sum_fn += Law::elastic_normal_force(law_, r_eff, overlap);
    });
    if (d.n_contacts > 0)
      d.fabric /= static_cast<double>(d.n_contacts);
    d.n_sliding    = n_sliding_;
    d.coordination = 2.0 * d.n_contacts / p_.size();
    std::size_t n0 = 0, n1 = 0;
    double      solid = 0.0, net = 0.0, net_torque = 0.0, radii = 0.0;
    for (std::size_t i = 0; i < p_.size(); ++i)
      {
        n0 += count[i] == 0;
        n1 += count[i] == 1;
        solid += Particles<dim>::volume(p_.radius[i], integration_.thickness);
        net += p_.force[i].norm();
        net_torque += std::sqrt(squared_norm(p_.torque[i]));
        radii += p_.radius[i];
      }
    const double denominator = static_cast<double>(p_.size() - n0 - n1);
    d.mechanical_coordination = denominator > 0 ? (2.0 * d.n_contacts - n1) / denominator : 0.0;
    d.n_particles             = p_.size();
    d.n_network               = p_.size() - n0 - n1;
    const double volume       = rve_volume();
    d.packing_fraction        = solid / volume;
    d.unbalanced_force_ratio =
      (d.n_contacts > 0 && sum_fn > 0) ? (net / p_.size()) / (sum_fn / d.n_contacts) : 0.0;
    d.unbalanced_torque_ratio = (d.n_contacts > 0 && sum_fn > 0)
                                  ? (net_torque / p_.size()) / (sum_fn / d.n_contacts * radii / p_.size())
                                  : 0.0;
    d.kinetic_energy = kinetic_energy();
    return d;
  }

  template <int dim, class Law>
  double DemSystem<dim, Law>::kinetic_energy() const
  {
    sync_particles();
    double ke = 0.0;
    for (std::size_t i = 0; i < p_.size(); ++i)
      ke += 0.5 * p_.mass[i] * p_.v[i].squaredNorm() + 0.5 / p_.inv_inertia[i] * squared_norm(p_.omega[i]);
    return ke;
  }

  template <int dim, class Law>
  double DemSystem<dim, Law>::elastic_energy() const
  {
    sync_particles();
    const auto     offsets   = cell_.image_offsets();
    const Rot<dim> no_moment = RotationTraits<dim>::zero();
    double         e         = 0.0;
    for (std::size_t c = 0; c < pairs_.size(); ++c)
      {
        const uint32_t i = pairs_.i[c], j = pairs_.j[c];
        const double   sumr = p_.radius[i] + p_.radius[j];
        const double   dist = (p_.x[j] - p_.x[i] + offsets[pairs_.image[c]]).norm();
        if (dist < sumr)
          e += Law::elastic_energy(law_, history_[c], rolling_moment_.empty() ? no_moment : rolling_moment_[c],
                                   sumr - dist, p_.radius[i] * p_.radius[j] / sumr);
      }
    return e;
  }

  template <int dim, class Law>
  EnergyBalance DemSystem<dim, Law>::energy_balance() const
  {
    EnergyBalance e = energy_;
    if (!energy_started_)
      e = EnergyBalance{}, e.initial = elastic_energy() + kinetic_energy();
    e.elastic       = elastic_energy();
    e.kinetic       = kinetic_energy();
    return e;
  }

  template <int dim, class Law>
  void DemSystem<dim, Law>::reset_energy_balance()
  {
    energy_         = EnergyBalance{};
    energy_started_ = false; // captured at the next advance()
  }

  template <int dim, class Law>
  void DemSystem<dim, Law>::zero_velocities()
  {
    energy_.removed += kinetic_energy(); // brings p_ up to date
    packed_behind_ = true;
    std::fill(p_.v.begin(), p_.v.end(), Vec<dim>::Zero());
    std::fill(p_.omega.begin(), p_.omega.end(), RotationTraits<dim>::zero());
    kinetic_energy_ = 0.0;
  }

  template <int dim, class Law>
  void DemSystem<dim, Law>::check_state() const
  {
    const auto fail = [](const std::string &why) {
      throw SimulationError("a DEM state that cannot be (corrupt, or from another build?): " + why);
    };
    sync_particles();
    const std::size_t n = p_.s.size();
    if (n == 0)
      fail("no particles");
    for (const std::size_t size : {p_.x.size(), p_.v.size(), p_.omega.size(), p_.force.size(), p_.torque.size(),
                                   p_.radius.size(), p_.mass.size(), p_.inv_mass.size(), p_.inv_inertia.size(),
                                   p_.id.size()})
      if (size != n)
        fail("particle arrays of " + std::to_string(n) + " and " + std::to_string(size) + " entries");
    const auto finite = [](const auto &v) {
      if constexpr (std::is_arithmetic_v<std::decay_t<decltype(v)>>)
        return std::isfinite(v);
      else
        return v.allFinite();
    };
    for (std::size_t k = 0; k < n; ++k)
      {
        if (!finite(p_.s[k]) || !finite(p_.x[k]) || !finite(p_.v[k]) || !finite(p_.omega[k]) || !finite(p_.force[k]) ||
            !finite(p_.torque[k]))
          fail("particle " + std::to_string(k) + " has a non-finite position, velocity or force");
        if (!(p_.radius[k] > 0) || !(p_.mass[k] > 0) || !(p_.inv_mass[k] > 0) || !(p_.inv_inertia[k] > 0) ||
            !std::isfinite(p_.radius[k] + p_.mass[k] + p_.inv_mass[k] + p_.inv_inertia[k]))
          fail("particle " + std::to_string(k) + " has a radius, mass or inertia that is not positive and finite");
      }
    if ((!s_ref_.empty() && s_ref_.size() != n) || (!s_search_ref_.empty() && s_search_ref_.size() != n))
      fail("Verlet reference positions for " + std::to_string(s_ref_.size()) + " of " + std::to_string(n) + " particles");
    const std::size_t n_images = cell_.image_offsets().size();
    const auto        rows     = [&](const PairList &list, const char *what) {
      if (list.j.size() != list.i.size() || list.image.size() != list.i.size())
        fail(std::string(what) + " arrays of different lengths");
      for (std::size_t c = 0; c < list.size(); ++c)
        if (list.i[c] >= n || list.j[c] >= n || list.image[c] >= n_images)
          fail(std::string(what) + " row " + std::to_string(c) + " names particles " + std::to_string(list.i[c]) +
               ", " + std::to_string(list.j[c]) + " of " + std::to_string(n) + " (image " +
               std::to_string(list.image[c]) + ")");
    };
    rows(pairs_, "contact");
    rows(search_pairs_, "search");
    if (history_.size() != pairs_.size() || (!rolling_moment_.empty() && rolling_moment_.size() != pairs_.size()))
      fail("contact histories for " + std::to_string(history_.size()) + " of " + std::to_string(pairs_.size()) +
           " contact rows");
    if (!(skin_ >= 0) || !(search_skin_ >= 0) || !std::isfinite(skin_ + search_skin_) ||
        !(max_displacement_sq_ >= 0) || !std::isfinite(max_displacement_sq_) ||
        max_radius_ != *std::max_element(p_.radius.begin(), p_.radius.end()))
      fail("Verlet list parameters that do not fit the particles");
    if (!L_.allFinite() || !stress_contact_.allFinite() || !stress_kinetic_.allFinite() || !stress_viscous_.allFinite() ||
        !H_ref_.allFinite() || !H_search_ref_.allFinite())
      fail("a non-finite stress, velocity gradient or reference cell");
    try
      {
        validate_law_parameters<Law>(law_);
        integration_.validate(dim);
      }
    catch (const std::exception &e)
      {
        fail(e.what());
      }
  }

  template <int dim, class Law>
  std::vector<typename DemSystem<dim, Law>::StoredHistory> DemSystem<dim, Law>::stored_histories() const
  {
    std::vector<StoredHistory> stored(history_.size());
    for (std::size_t c = 0; c < history_.size(); ++c)
      stored[c] = {history_[c], rolling_moment_.empty() ? RotationTraits<dim>::zero() : rolling_moment_[c]};
    return stored;
  }

  template <int dim, class Law>
  void DemSystem<dim, Law>::restore_histories(const std::vector<StoredHistory> &stored)
  {
    history_.resize(stored.size());
    for (std::size_t c = 0; c < stored.size(); ++c)
      history_[c] = stored[c].history;
    rolling_moment_.clear();
    if (Law::has_rolling(law_))
      for (const StoredHistory &h : stored)
        rolling_moment_.push_back(h.moment);
  }

#define FE2DEM_INSTANTIATE(dim, Law) template class DemSystem<dim, Law>;
  FE2DEM_FOR_EACH_SYSTEM(FE2DEM_INSTANTIATE)
#undef FE2DEM_INSTANTIATE
} // namespace fe2dem::micro
