// The RVE as the coupling sees it: a value type (copying clones it, no globals) that answers a
// target macro strain from its last committed state, and commits or rolls back that trial.
#pragma once

#include <fe2dem/micro/dem_system.h>

#include <string>

namespace fe2dem::micro
{
  struct RveParameters
  {
    unsigned long loading_steps          = 2000;  ///< DEM steps from the committed to the target strain ...
    double        loading_strain_rate    = 0.0;   ///< ... or, when > 0, as many as this rate [1/s] needs
    /// ... or, when > 0, as many as keep the drive's inertial number I = rate d sqrt(rho / p) at this value,
    /// loading_steps at most (p of the state the drive starts from; loading_steps where p <= 0)
    double        loading_inertial_number = 0.0;
    double        unbalanced_tolerance   = 1e-2;  ///< relaxation ends below this unbalanced-force ratio ...
    double        kinetic_ratio_tolerance = 1e-4; ///< ... and kinetic / elastic energy below this
    unsigned long max_relaxation_steps   = 20000; ///< relaxation cap
    unsigned      check_every            = 50;
    /// The cell is driven to F = exp(eps) instead of I + eps: det F = exp(tr eps), so that equal
    /// volumetric strains give equal RVE volumes at any strain (the logarithmic strain of a stretch:
    /// Miehe, Apel & Lambrecht, CMAME 191 (2002) 5383); the same to first order in eps.
    bool          exponential_map        = false;
    /// A new trial continues from the last one (not failed, not rolled back) instead of the committed
    /// state: the drive covers only the change of strain between them, so that Newton's corrections cost
    /// in proportion to their size with a strain rate or an inertial number. The strain path inside an
    /// increment then follows the Newton iterates (a history-dependent answer; its error is measured in
    /// doc/results/2026-12-24-continued-trials.md).
    bool          continue_trials        = false;
    /// Each drive starts the particles on the non-affine motion that the network of the state it starts
    /// from predicts for the increment (micro/network_tangent.h relaxed_network: velocities u / T and
    /// rotation rates theta / T over the drive's time T, taken off again at its end), so that the dynamics
    /// only relaxes what the linear network does not foresee: sliding, contacts made or lost (issue 25, 2;
    /// continuumization paper eq. 42). No prediction where the network has none (rolling resistance).
    bool          network_predictor      = false;

    void validate() const;
    /// Loading steps for a change of the deformation gradient: loading_steps, or with a strain rate the
    /// steps in which its largest component changes at that rate (at least one), or with an inertial
    /// number those of the rate I / inertial_time (inertial_time = d sqrt(rho / p), 0: no pressure).
    unsigned long steps_for(double largest_strain_change, double time_step, double inertial_time = 0.0) const;
  };

  enum class RveStatus
  {
    converged,       ///< quasi-static criteria met
    step_cap_reached, ///< the relaxation cap came first: the stress is reported with this flag
    failed           ///< the simulation could not go on (message says why); no stress is reported
  };

  template <int dim>
  struct RveResponse
  {
    Mat<dim>         stress = Mat<dim>::Zero(); ///< tension positive; zero when failed
    Diagnostics<dim> diagnostics;
    RveStatus        status = RveStatus::failed;
    unsigned long    steps  = 0; ///< DEM steps used (loading + relaxation)
    std::string      message;
  };

  /// An RVE that carries no load-bearing network: no contacts, or a mechanical coordination Z_m below
  /// d + 1, the fewest contacts per particle of any rigid packing, frictional or not (Maxwell's constraint
  /// counting; frictional isostatic packings have Z = d + 1, frictionless ones 2 d: van Hecke, J. Phys.
  /// Condens. Matter 22 (2010) 033101). A granular gas whose stress is that of a few collisions: seen on
  /// prm/rve/dilatant_path_2d.prm once the packing comes apart (Z 0.01-0.025 with Z_m = 0), and on a
  /// 100-disk packing opened by 1 % (a chain of three left: Z_m = 2). On that path Z_m stays above 3 until
  /// the collapse (doc/results/2026-12-biaxial-band.md). Z_m counts only the particles with two contacts or more, so a
  /// gas with one small rigid cluster passes it: a band point of prm/fe2/biaxial_2d.prm (4 x 8) was
  /// committed with 8 contacts, Z_m = 3.0 and p = 4e-4 Pa. A load-bearing network holds most of the
  /// particles (rattlers are some 10-20 % of a jammed frictional packing: 87 % of the 400 disks were in
  /// the network of a band point at its critical state, p = 61 kPa), so fewer than half is a gas too.
  /// The FE2 coupling reports such an answer as failed, never averaged in.
  /// The cell deformation a strain asks for: I + sym(eps), or exp(sym(eps)) with the exponential map.
  template <int dim>
  Mat<dim> deformation_for(const Mat<dim> &strain, bool exponential_map);
  /// The strain of a cell deformation F, inverse of deformation_for: sym(F) - I, or log(sym(F)).
  template <int dim>
  Mat<dim> strain_of(const Mat<dim> &F, bool exponential_map);

  /// The Hencky (logarithmic, Eulerian) strain log V = log(F F^T) / 2 of a full deformation gradient.
  template <int dim>
  Mat<dim> hencky_strain(const Mat<dim> &F);
  /// R of the polar decomposition F = R U (I for a symmetric F).
  template <int dim>
  Mat<dim> polar_rotation(const Mat<dim> &F);

  /// d sqrt(rho / p) of a state, d the mean diameter, p = -tr(sigma) / dim of its last force pass: the
  /// inertial number of a strain rate g is I = g d sqrt(rho / p) (GDR MiDi, Eur. Phys. J. E 14 (2004)
  /// 341; quasi-static below about 1e-3: da Cruz et al., Phys. Rev. E 72 (2005) 021309). 0 where p <= 0.
  template <int dim, class Law>
  double inertial_time(const DemSystem<dim, Law> &system);

  template <int dim>
  bool came_apart(const Diagnostics<dim> &d)
  {
    return d.n_contacts == 0 || d.mechanical_coordination < dim + 1 || 2 * d.n_network < d.n_particles;
  }

  template <int dim, class Law>
  class Rve
  {
  public:
    /// A prepared system; its current cell is the reference (zero strain).
    Rve(const DemSystem<dim, Law> &prepared, const RveParameters &parameters);

    /// Drives the cell from the committed state to F = I + strain (small-strain tensor, symmetric part
    /// used) along F(t) = F_c + (t/T)(F_target - F_c), evaluated from the path, then relaxes at fixed cell.
    RveResponse<dim> apply_strain(const Mat<dim> &strain);
    /// The same drive on a copy of the committed state, leaving the trial alone (a tangent probe).
    RveResponse<dim> probe(const Mat<dim> &strain) const;
    /// Drives the cell from the committed state to the full deformation gradient F (H = F H0, not
    /// symmetrised: rotations too) along the path of constant velocity gradient between them,
    /// F(t) = exp((t/T) log(F F_c^-1)) F_c (rigid when F F_c^-1 is a rotation), then relaxes at fixed cell.
    /// Fails (status failed, message) when F F_c^-1 has no real logarithm: det <= 0, or a half turn.
    RveResponse<dim> apply_deformation(const Mat<dim> &F);
    RveResponse<dim> probe_deformation(const Mat<dim> &F) const;
    void             commit();   ///< the last trial becomes the committed state (refused if it failed)
    void             rollback(); ///< forget the last trial
    /// Replaces the committed state (an RVE moved from another rank); no trial afterwards.
    void restore_committed(const DemSystem<dim, Law> &state)
    {
      committed_ = trial_ = state;
      has_trial_ = trial_failed_ = false;
    }

    const DemSystem<dim, Law> &committed() const { return committed_; }
    const DemSystem<dim, Law> &trial() const { return trial_; }
    Mat<dim>                   committed_strain() const { return committed_.cell().small_strain(); }
    const RveParameters       &parameters() const { return parameters_; }

  private:
    /// The network predictor's rates for a drive of n steps from F_start to F_target, indexed by particle
    /// id (empty where the network has none).
    struct Predictor
    {
      std::vector<Vec<dim>> v;
      std::vector<Rot<dim>> omega;
    };
    static Predictor predict(DemSystem<dim, Law> &system, const Mat<dim> &F_target, const Mat<dim> &F_start,
                             unsigned long n);
    /// Adds sign times the predicted rates to the particles' velocity and spin fluctuations.
    static void add_motion(DemSystem<dim, Law> &system, const Predictor &rates, double sign);
    /// Drives `system` from its own state to the strain and relaxes it (apply_strain's work).
    RveResponse<dim> drive(DemSystem<dim, Law> &system, const Mat<dim> &strain) const;
    /// ... to F along the constant velocity gradient (apply_deformation's work).
    RveResponse<dim> drive_deformation(DemSystem<dim, Law> &system, const Mat<dim> &F) const;
    /// The relaxation after the loading steps and the response it gives.
    void relax_into(DemSystem<dim, Law> &system, RveResponse<dim> &response) const;
    /// The loading steps along path(F_start) (a function of t in (0, 1] giving F) to F_target, then the
    /// relaxation; a failure (thrown by the path or the steps) is the response's status and message.
    template <class Path>
    RveResponse<dim> drive_along(DemSystem<dim, Law> &system, const Mat<dim> &F_target, Path path) const;
    /// The trial as drive(trial) leaves it, from the committed state.
    template <class Drive>
    RveResponse<dim> new_trial(Drive drive);

    DemSystem<dim, Law> committed_, trial_;
    RveParameters       parameters_;
    bool                has_trial_ = false, trial_failed_ = false;
  };
} // namespace fe2dem::micro
