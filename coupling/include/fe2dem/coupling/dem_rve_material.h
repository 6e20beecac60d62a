// A periodic DEM RVE at every material point: micro::Rve driven by the macro strain through its cell
// vectors from the converged state, relaxed to the quasi-static criteria, in the MPI pool of
// point_pool.h with finite-difference tangents. The prm section is Material/DEM RVE.
#pragma once

#include <fe2dem/coupling/material.h>
#include <fe2dem/coupling/point_pool.h>
#include <fe2dem/micro/contact_laws.h>
#include <fe2dem/micro/network_tangent.h>
#include <fe2dem/micro/rve.h>

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace dealii
{
  class ParameterHandler;
}

namespace fe2dem::coupling
{
  /// What a point answers when its packing came apart (micro::came_apart): fail (the macro step is cut
  /// back), sigma = 0 with a zero tangent, or the stress its contacts still carry.
  enum class ApartRule
  {
    cut_back,
    stress_free,
    relaxed_stress
  };

  struct DemRveParameters
  {
    std::string packing        = "generate"; ///< generate | file
    std::string packing_file;
    std::string initialisation = "one packing"; ///< one packing | ensemble | per point
    unsigned    ensemble_size  = 4;
    double      ensemble_block_size = 0; ///< ensemble: 0 by the point id, > 0 by the block of x [m]
    unsigned    n_particles    = 400;
    double      r_min = 0.9e-3, r_max = 1.1e-3, gas_fraction = 0.3;
    unsigned    seed = 1;
    double      preparation_pressure = 1e5, compaction_friction = 0, compaction_damping = 0.2;
    double      loading_damping = 0.1;
    ApartRule   apart_rule = ApartRule::cut_back; ///< when the packing comes apart
    /// 'friction factor': the contact friction of the point at x is the law's times this (>= 0), e.g. a
    /// weak zone that places the band (issue 26, 3); empty: 1 everywhere, the points unchanged.
    std::string friction_factor = "1";
    std::function<double(const std::array<double, 3> &)> friction_factor_at;

    micro::ContactLawParameters             contact_law; ///< the law and its parameters
    micro::IntegrationParameters            integration;
    micro::RveParameters                    rve;
    PoolParameters                          pool;

    static void declare(dealii::ParameterHandler &prm); ///< inside the current subsection
    void        parse(dealii::ParameterHandler &prm);
  };

  /// The DEM RVE of one material point as a pool Point.
  template <int dim, class Law>
  class DemPoint
  {
  public:
    /// apart_rule: what a packing that came apart answers (ApartRule).
    explicit DemPoint(const micro::Rve<dim, Law> &rve, ApartRule apart_rule = ApartRule::cut_back);

    /// Finite strain: apply and probe take H = F - I (the cell driven to F H0 along a constant velocity
    /// gradient, micro::Rve::apply_deformation) and answer P = J sigma F^-T.
    /// Throws base::InputError for `cell deformation = exp(strain)`, a small-strain map.
    void             set_kinematics(Kinematics kinematics);
    PointAnswer<dim> apply(const Tensor2<dim> &strain);
    PointAnswer<dim> probe(const Tensor2<dim> &strain) const;
    PointAnswer<dim> committed_answer() const;
    void             commit();
    void             rollback() { rve_.rollback(); }
    /// The affine contact-stiffness tangent of the trial (or committed) state, no probes; with finite
    /// strain as dP/dF of a Jaumann rate with that stiffness (coupling/finite_strain.h).
    Tensor4<dim>     affine_tangent() const;
    /// The relaxed tangent of the trial state's contact network (micro/network_tangent.h), none where the
    /// network cannot give one (no contacts, rolling resistance, a singular network).
    std::optional<Tensor4<dim>> relaxed_tangent() const;

    /// The answer of the committed state's elastic contact network (micro/network_tangent.h) to the
    /// strain, and its tangent, where the increment keeps that network elastic with the margin (issue 25,
    /// 3: a quiet point); none otherwise, or where the network has none (rolling resistance, no contacts).
    std::optional<std::pair<PointAnswer<dim>, Tensor4<dim>>> quiet_answer(const Tensor2<dim> &strain,
                                                                          double margin) const;

    /// p, q, Z, Z_m, packing fraction, fabric anisotropy, sliding fraction, DEM steps of the last
    /// committed answer, boundary work per volume since the preparation.
    static std::vector<std::string> diagnostic_names();
    void                            diagnostics(double *values) const;

    /// The committed state as bytes and back (moving the point to another rank).
    std::vector<char> save() const;
    void              load(const std::vector<char> &bytes);

    const micro::Rve<dim, Law> &rve() const { return rve_; }

    /// The contact-law and integration parameters of the committed state that differ from those the
    /// point was set up with (after load(): the checkpoint's against the prm's), "name = prm value
    /// (checkpoint: value)" each; empty when none does.
    std::string setup_differences() const;

  private:
    PointAnswer<dim> convert(const micro::RveResponse<dim> &r) const;
    /// With finite strain: the answer's Cauchy stress as P at F.
    PointAnswer<dim> to_first_piola(PointAnswer<dim> a, const micro::Mat<dim> &F) const;

    micro::Rve<dim, Law>         rve_;
    typename Law::Parameters     setup_law_;
    micro::IntegrationParameters setup_integration_;
    double               trial_steps_ = 0, committed_steps_ = 0;
    bool                 finite_strain_ = false;
    ApartRule            apart_rule_ = ApartRule::cut_back;
    /// the committed state's elastic network, built at the first quiet_answer after a commit
    mutable std::shared_ptr<const micro::ElasticNetwork<dim>> network_;
  };

  /// Loads the DEM state of the bytes DemPoint::save wrote (one point of a checkpoint) into `system`,
  /// a system of the same dimension and contact law; returns the DEM steps of its last committed answer.
  template <int dim, class Law>
  double load_point_bytes(const std::vector<char> &bytes, micro::DemSystem<dim, Law> &system);

  /// The ensemble packing (0 .. ensemble size - 1) of the point `id` at `x`: drawn from the id, or with
  /// `ensemble block size` b > 0 from the block floor(x / b) of a grid from the origin, so that every
  /// mesh samples the same material field (a mesh-convergence study compares like with like).
  unsigned ensemble_member(const DemRveParameters &p, const MaterialPointId &id, const std::array<double, 3> &x);

  /// Prepares the packings of the prm (all ranks prepare the same ones, deterministically) and
  /// returns the pool. Throws base::InputError for bad input.
  template <int dim>
  /// With PointStates::from_checkpoint (a restart) or checked (--check) the points start from uncompacted gases (no
  /// preparation work) that the checkpoint overwrites.
  std::unique_ptr<MaterialEvaluator<dim>> make_dem_rve_material(const DemRveParameters &parameters, MPI_Comm comm,
                                                                PointStates states = PointStates::prepared);
} // namespace fe2dem::coupling
