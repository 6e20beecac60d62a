// The periodic DEM engine: particles in a deformable periodic cell, one contact law, leapfrog
// integration with rotations, Cundall's local damping, homogenized outputs.
#pragma once

#include <fe2dem/micro/contact_laws.h>
#include <fe2dem/micro/neighbor_list.h>
#include <fe2dem/micro/particles.h>
#include <fe2dem/micro/periodic_cell.h>

#include <string>
#include <array>
#include <vector>

namespace dealii
{
  class ParameterHandler;
}

namespace fe2dem::micro
{
  struct IntegrationParameters
  {
    double time_step        = 1e-6; ///< s
    double density          = 2650; ///< kg/m^3
    double thickness        = 1.0;  ///< 2D only: disk (cylinder) thickness, m
    double local_damping    = 0.0;  ///< Cundall's non-viscous damping coefficient alpha in [0, 1)
    double skin_ratio       = 0.03; ///< Verlet skin / smallest radius: the rows the force pass runs over
    double search_skin_ratio = 0.4; ///< skin of the linked-cell search / smallest radius (>= skin_ratio)
    double time_step_safety = 0.9;  ///< a time step above safety * critical is refused
    double coordination_estimate = 0.0; ///< Z used by the critical time step before contacts exist (0: 2 dim + 1)
    bool   kinetic_stress   = false;    ///< add the kinetic term of velocity fluctuations to the stress
    bool   track_energy     = false;    ///< dissipation bookkeeping (energy balance)
    double runaway_factor   = 100.0;    ///< kinetic energy above this times the energy supplied is an error

    void        validate(int dim) const;
    static void declare(dealii::ParameterHandler &prm);
    void        parse(dealii::ParameterHandler &prm);
  };

  /// The entries in which two sets differ, "name = a (label: b)" each (as law_parameter_differences).
  std::string integration_parameter_differences(const IntegrationParameters &a, const IntegrationParameters &b,
                                                const std::string &label);

  /// Homogenized state of the RVE (lecture week 7; Thornton, Géotechnique 50 (2000) 43 for Z_m).
  template <int dim>
  struct Diagnostics
  {
    Mat<dim>    stress;                 ///< Love-Weber (+ kinetic) average stress at rest, tension positive
    double      viscous_stress_ratio = 0; ///< |dashpots' part of the contact stress| / |elastic part| (Frobenius)
    Mat<dim>    fabric;                 ///< F = (1/Nc) sum n (x) n over touching contacts
    double      pressure            = 0; ///< -tr(sigma)/dim, positive in compression
    std::size_t n_contacts          = 0;
    std::size_t n_sliding           = 0;
    double      coordination        = 0; ///< Z = 2 Nc / Np
    double      mechanical_coordination = 0; ///< Z_m = (2 Nc - N1) / (Np - N0 - N1)
    std::size_t n_particles         = 0; ///< Np
    std::size_t n_network           = 0; ///< Np - N0 - N1: particles with two contacts or more
    double      packing_fraction    = 0;
    double      unbalanced_force_ratio = 0; ///< mean |net force| / mean |contact force|
    /// mean |net torque| / (mean |contact force| mean radius): the rotational part of the balance (issue 25, 2)
    double      unbalanced_torque_ratio = 0;
    double      kinetic_energy      = 0;
    double      max_overlap_ratio   = 0; ///< max overlap / r_eff
  };

  /// Energy bookkeeping: boundary work = elastic + friction + damping + kinetic (+ initial energy).
  struct EnergyBalance
  {
    double boundary_work = 0, elastic = 0, kinetic = 0;
    double friction = 0, dashpot = 0, local_damping = 0, rolling = 0;
    double initial = 0; ///< elastic + kinetic energy at the start of the bookkeeping
    double removed = 0; ///< kinetic energy taken out by zero_velocities()
    double dissipated() const { return friction + dashpot + local_damping + rolling; }
    /// (work + initial) - (stored + dissipated + kinetic + removed)
    double residual() const { return boundary_work + initial - (elastic + kinetic + dissipated() + removed); }
  };

  template <int dim, class Law>
  class DemSystem
  {
  public:
    using LawParameters = typename Law::Parameters;
    using History       = typename Law::template History<dim>;
    /// A contact row as the state files store it: the law's history and the rolling moment (zero
    /// without rolling resistance), one layout whatever the scene.
    struct StoredHistory
    {
      History  history;
      Rot<dim> moment;
    };

    /// Particles at real positions x (any image) with radii, in the given cell.
    DemSystem(const PeriodicCell<dim> &cell, const std::vector<Vec<dim>> &positions, const std::vector<double> &radii,
              const LawParameters &law, const IntegrationParameters &integration);

    /// Contact pass at the current configuration: forces, torques, stress (once per configuration;
    /// a second call before advance() does nothing).
    void compute_forces();
    /// Integrates to t + dt with the cell matrix H_next at t + dt (the driver's choice).
    void advance(const Mat<dim> &H_next);
    /// One step with a prescribed next cell matrix.
    void step(const Mat<dim> &H_next)
    {
      compute_forces();
      advance(H_next);
    }

    // --- state
    const PeriodicCell<dim>   &cell() const { return cell_; }
    PeriodicCell<dim>         &cell() { return cell_; }
    /// The particle arrays, brought up to date with the packed copies the steps work on. A mutable
    /// reference may be written (velocities, say) until the next step; the packed copies are refreshed
    /// from it then.
    const Particles<dim> &particles() const
    {
      sync_particles();
      return p_;
    }
    Particles<dim> &particles()
    {
      sync_particles();
      packed_behind_ = true;
      return p_;
    }
    const PairList            &pairs() const { return pairs_; }
    const std::vector<History> &histories() const { return history_; }
    /// Rolling-resistance moments per contact row (empty without rolling resistance).
    const std::vector<Rot<dim>> &rolling_moments() const { return rolling_moment_; }
    std::size_t                n_particles() const { return p_.size(); }
    /// Current index of the particle created as number id (indices change with spatial re-sorting).
    std::size_t                index_of(uint32_t id) const;
    double                     time() const { return time_; }
    unsigned long              step_count() const { return steps_; }
    double                     time_step() const { return integration_.time_step; }
    const LawParameters       &law_parameters() const { return law_; }
    void                       set_law_parameters(const LawParameters &law);
    const IntegrationParameters &integration_parameters() const { return integration_; }
    void                       set_local_damping(double alpha);
    /// Sets the time step WITHOUT the check against the estimate, and without the running check unless
    /// asked: for the stability study of issue 29 and the peers' benchmark case only (bench/, which say so
    /// in their output); runs use the checked parameter.
    void set_time_step_unchecked(double dt, bool running_check = false)
    {
      integration_.time_step = dt;
      time_step_unchecked_   = !running_check;
    }
    /// Velocity gradient applied over the last step (H_{n+1} - H_n) H_{n+1/2}^{-1} / dt.
    const Mat<dim>            &velocity_gradient() const { return L_; }

    /// Average stress of the last force pass (contact part, plus the kinetic part when asked).
    /// The stress at rest: the elastic contact forces (the dashpots' part left out) plus the kinetic term
    /// where asked. The RVE answers with it (issue 30: a lattice that relaxes at once kept the dashpot
    /// forces of its last driving step).
    Mat<dim> stress() const { return stress_contact_ - stress_viscous_ + stress_kinetic_; }
    /// The stress the moving cell's boundary feels, dashpots included: what the servo controls drive.
    Mat<dim> boundary_stress() const { return stress_contact_ + stress_kinetic_; }
    /// The dashpots' part of the contact stress (zero without damping).
    const Mat<dim> &viscous_stress() const { return stress_viscous_; }
    const Mat<dim> &contact_stress() const { return stress_contact_; }
    std::size_t     n_touching() const { return n_touching_; }
    unsigned long   n_rebuilds() const { return n_rebuilds_; }
    /// Verlet lists taken again from the rows of the last linked-cell search (no search, no re-sort).
    unsigned long   n_refilters() const { return n_refilters_; }

    Diagnostics<dim> diagnostics() const;
    /// Affine (Voigt) contact-stiffness tangent C_ijkl = (1/V) sum_c K_ik l_j l_l with
    /// K = k_n n (x) n + k_t (I - n (x) n) over the touching contacts, sliding ones included, minor-
    /// symmetrized; index ((i dim + j) dim + k) dim + l. The continuumization paper's D = H^T K H
    /// (eq. 33) with the affine (locked) kinematics; an upper bound of the relaxed stiffness.
    std::array<double, dim * dim * dim * dim> affine_stiffness() const;
    double           kinetic_energy() const;
    double           elastic_energy() const;
    EnergyBalance    energy_balance() const;
    /// Restarts the energy bookkeeping: initial = elastic + kinetic energy at the next advance(), so that
    /// velocities set in between count as initial energy.
    void             reset_energy_balance();

    /// Volume of the RVE: the cell volume in 3D, the cell area times the disk thickness in 2D (stress
    /// is force per unit length divided by the thickness).
    double rve_volume() const { return cell_.volume() * (dim == 2 ? integration_.thickness : 1.0); }

    /// Critical time step estimate: the network's with contacts, the prospective one without.
    double critical_time_step() const;
    /// The estimate from each particle's own contacts (see dem_system.cc); infinite without contacts.
    double network_critical_time_step() const;
    /// The estimate for a packing about to form contacts: an isotropic network of coordination
    /// max(2 dim + 1, Z), the lightest particle, the stiffest spring (see dem_system.cc).
    double prospective_critical_time_step() const;

    /// Zeroes all velocities (translational and angular fluctuations).
    void zero_velocities();
    /// Forces a Verlet-list rebuild (wrap, spatial re-sort, pair search, history merge).
    void rebuild_neighbor_list();
    /// Forces the Verlet list to be taken again from the rows of the last search (histories carried over).
    void refilter_verlet_list();

    /// Throws SimulationError naming the first inconsistency of a loaded state: array sizes that differ,
    /// a contact or search row naming a particle or periodic image that does not exist, a non-finite or
    /// non-positive value where the step needs a finite or positive one (issue 28, 6).
    void check_state() const;

    /// Visits every member that defines the state (for save/load; see state_file.h): visitor(name, member).
    /// Scratch buffers are rebuilt by every force pass and are not part of the state.
    template <class Visitor>
    void visit_state(Visitor &&visit)
    {
      sync_particles();
      packed_behind_ = true; // a load writes p_
      Mat<dim> H0 = cell_.reference_matrix(), F = cell_.deformation(), H = cell_.matrix();
      visit("cell/reference", H0);
      visit("cell/deformation", F);
      visit("cell/matrix", H);
      cell_.restore(H0, F, H);
      visit("particles/s", p_.s), visit("particles/x", p_.x), visit("particles/v", p_.v);
      visit("particles/omega", p_.omega), visit("particles/force", p_.force), visit("particles/torque", p_.torque);
      visit("particles/radius", p_.radius), visit("particles/mass", p_.mass), visit("particles/inv_mass", p_.inv_mass);
      visit("particles/inv_inertia", p_.inv_inertia), visit("particles/id", p_.id);
      visit("law", law_), visit("integration", integration_);
      visit("contacts/i", pairs_.i), visit("contacts/j", pairs_.j), visit("contacts/image", pairs_.image);
      std::vector<StoredHistory> stored = stored_histories();
      visit("contacts/history", stored);
      visit("verlet/s_ref", s_ref_), visit("verlet/H_ref", H_ref_), visit("verlet/skin", skin_);
      visit("verlet/max_radius", max_radius_), visit("verlet/max_displacement_sq", max_displacement_sq_);
      visit("search/i", search_pairs_.i), visit("search/j", search_pairs_.j), visit("search/image", search_pairs_.image);
      visit("search/s_ref", s_search_ref_), visit("search/H_ref", H_search_ref_), visit("search/skin", search_skin_);
      visit("step/n_refilters", n_refilters_);
      visit("step/L", L_), visit("step/stress_contact", stress_contact_), visit("step/stress_kinetic", stress_kinetic_);
      visit("step/stress_viscous", stress_viscous_);
      visit("step/n_touching", n_touching_), visit("step/n_sliding", n_sliding_), visit("step/time", time_);
      visit("step/steps", steps_), visit("step/n_rebuilds", n_rebuilds_), visit("energy", energy_);
      visit("step/kinetic_energy", kinetic_energy_), visit("step/forces_current", forces_current_);
      visit("step/energy_started", energy_started_);
      restore_histories(stored);
    }

  private:
    /// visit(i, j, branch l, normal n, overlap, r_eff) for every touching contact.
    template <class Visitor>
    void for_each_touching(Visitor &&visit) const;
    /// The force pass over the Verlet rows, chunk by chunk (dem_system.cc): which rows touch, their
    /// geometry into SIMD lanes, the contact law over the lanes, the forces onto the particles.
    template <class F>
    void contact_pass();
    template <class F>
    struct ContactChunk;
    template <class F>
    void find_touching(ContactChunk<F> &chunk, std::size_t first_row) const;
    template <class F>
    void gather_contacts(ContactChunk<F> &chunk) const;
    template <class F>
    void apply_law(ContactChunk<F> &chunk) const;
    template <class F>
    void accumulate(ContactChunk<F> &chunk) const;
    template <class F>
    void integrate(const Mat<dim> &H_next);
    void check_finite_and_bounded() const;
    /// Throws SimulationError when the time step exceeds the network's estimate (at new Verlet lists).
    void          check_running_time_step();
    bool          time_step_unchecked_ = false; ///< set_time_step_unchecked: no running check either (a study)
    unsigned long last_running_check_  = 0;     ///< step of the last running check (not state: a schedule)

  public:
    /// Steps between two running checks of the time step, at least (dem_system.cc).
    static constexpr unsigned long running_check_interval = 1000;

  private:
    /// p_.x, p_.v, p_.force, p_.torque from the packed copies, when these are newer.
    void sync_particles() const;
    /// The packed copies (positions, velocities, last forces) from p_, when p_ is newer.
    void refresh_packed();
    bool needs_refilter(const Mat<dim> &H) const;
    /// At a refilter: has the motion since the last search (max |H (s - s_search_ref)|, evaluated now)
    /// used up the search skin?
    bool needs_search(const Mat<dim> &H) const;
    /// The search rows within r_i + r_j + skin_ at the positions p_.x.
    PairList within_verlet_skin(const PairList &rows) const;
    double   approach_bound(double max_d2, const Mat<dim> &H, const Mat<dim> &H_then, double skin) const;
    /// An old row re-keyed for a new list (reversed: i and j swapped), sorted by (i, j, image).
    struct CarriedRow
    {
      uint32_t i, j;
      uint8_t  image;
      uint32_t row;
      bool     reversed;
    };
    /// Does row c hold a history or rolling moment to carry over?
    bool carries_state(std::size_t row) const;
    /// Makes fresh the Verlet list, with the histories and rolling moments of the old rows it keeps.
    void carry_over(PairList &&fresh, const std::vector<CarriedRow> &old);

    PeriodicCell<dim>     cell_;
    /// Between steps the packed copies below hold the current x, v and the last forces, torques; p_'s
    /// arrays of these follow on demand (sync_particles), so that a step streams each of them once.
    /// The const accessors therefore write p_: one system is not for concurrent readers.
    mutable Particles<dim> p_;
    mutable bool           particles_behind_ = false; ///< p_.x, v, force, torque older than the packed copies
    bool                   packed_behind_    = true;  ///< the packed copies older than p_
    LawParameters         law_;
    IntegrationParameters integration_;

    std::vector<StoredHistory> stored_histories() const;
    void                       restore_histories(const std::vector<StoredHistory> &stored);

    PairList              pairs_;
    std::vector<History>  history_;
    std::vector<Rot<dim>> rolling_moment_; ///< per row with rolling resistance, else empty (no stream)
    static constexpr int n_rot = dim == 3 ? 3 : 1;
    /// Packed per-particle line read by the force pass and updated by the integration: one whole cache
    /// line each (64 bytes in 3D).
    /// Without the alignment every other line was split in two (the vector is 16-byte aligned): the
    /// 64000-sphere shear ran 7 % slower (doc/results/2026-12-dem-engine-step.md).
    struct alignas(64) Body
    {
      double x[dim], radius, v[dim], inv_mass;
    };
    struct alignas(dim == 3 ? 64 : 32) Accumulator
    {
      double f[dim] = {}, t[n_rot] = {};
    };
    std::vector<Body>        bodies_;
    /// Between steps the accumulators hold the last forces; the pass zeroes each as the first row that
    /// names its particle comes up (no sweep of its own): zero_order_[zero_start_[c], zero_start_[c + 1])
    /// are the particles first named in chunk c of the rows. Planned again after every refresh_packed().
    std::vector<Accumulator> accumulators_;
    std::vector<uint32_t>    zero_order_, zero_start_;
    bool                     zero_plan_current_ = false;
    static constexpr std::size_t rows_per_chunk = 128;
    void                     plan_zeroing();
    std::vector<Rot<dim>>    spins_; ///< omega~ + cell spin
    Rot<dim>                 spins_cell_    = RotationTraits<dim>::zero(); ///< the cell spin in spins_
    bool                     spins_current_ = false; ///< spins_ = p_.omega + spins_cell_
    /// Two-level Verlet list: the linked-cell search keeps the rows within r_i + r_j + search skin
    /// (search_pairs_), the force pass runs over those within r_i + r_j + skin (pairs_), taken again from
    /// search_pairs_ when the particles have moved by half the skin; a new search only when the motion
    /// since the search could have brought a pair from outside it within the Verlet skin.
    PairList              search_pairs_;
    Mat<dim>              H_search_ref_; ///< cell at the last search
    double                search_skin_ = 0; ///< skin of the last search (the prm's, or less in a thin cell)
    std::vector<Vec<dim>> s_search_ref_; ///< reduced positions at the last search (read at refilters only)
    std::vector<Vec<dim>> s_ref_;   ///< reduced positions at the last refilter (or search)
    Mat<dim>             H_ref_;    ///< cell at the last refilter (or search)
    double               skin_ = 0, max_radius_ = 0;
    double               max_displacement_sq_ = 0; ///< max |H (s - s_ref)|^2 of the last step

    Mat<dim>    L_ = Mat<dim>::Zero();
    Mat<dim>    stress_contact_ = Mat<dim>::Zero(), stress_kinetic_ = Mat<dim>::Zero(), stress_viscous_ = Mat<dim>::Zero();
    std::size_t n_touching_ = 0, n_sliding_ = 0;
    double      time_ = 0;
    unsigned long steps_ = 0, n_rebuilds_ = 0, n_refilters_ = 0;

    EnergyBalance energy_;
    double        kinetic_energy_ = 0; ///< of the last step (half-step velocities)
    bool          forces_current_ = false;
    bool          energy_started_ = false;
  };

  /// Calls MACRO(dim, Law) for every instantiated system: dim 2 and 3 times every row of FE2DEM_CONTACT_LAWS.
#define FE2DEM_SYSTEM_IN_BOTH_DIMENSIONS(Law, MACRO) MACRO(2, Law) MACRO(3, Law)
#define FE2DEM_FOR_EACH_SYSTEM(MACRO) FE2DEM_CONTACT_LAWS(FE2DEM_SYSTEM_IN_BOTH_DIMENSIONS, MACRO)

  /// H(t) = exp(L t) H0: the cell path of a constant velocity gradient, evaluated, never accumulated.
  template <int dim>
  Mat<dim> constant_velocity_gradient_path(const Mat<dim> &L, double t, const Mat<dim> &H0);

  /// Verifies the time step against the estimate and throws InputError naming "time step" otherwise.
  void check_time_step(double time_step, double critical, double safety);
} // namespace fe2dem::micro
