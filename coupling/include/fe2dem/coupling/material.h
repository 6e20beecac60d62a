// The batched material-point interface between the macro solver and its materials (../../shared
// DESIGN.md, "coupling/"): the macro side sends the trial strains of one Newton iteration, gets
// stresses, tangents and a status back, then commits the converged state or rolls back a cut step.
// Analytic materials and the DEM RVE pool implement the same interface. No deal.II, no FE header.
#pragma once

#include <fe2dem/base/errors.h>
#include <fe2dem/coupling/tensor.h>

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace fe2dem::coupling
{
  /// A material point that keeps its name whatever the mesh partition or the number of ranks: a
  /// partition-independent key of its cell (coarse cell and refinement path) and the quadrature index.
  struct MaterialPointId
  {
    std::uint64_t cell = 0;
    std::uint32_t q    = 0;

    friend bool operator==(const MaterialPointId &a, const MaterialPointId &b) { return a.cell == b.cell && a.q == b.q; }
    friend bool operator<(const MaterialPointId &a, const MaterialPointId &b)
    {
      return a.cell < b.cell || (a.cell == b.cell && a.q < b.q);
    }
  };

  /// "cell c, q k": how logs and messages name a material point.
  /// How the point states of a material begin: prepared from the prm, or loaded from a checkpoint right
  /// after set-up (a restart), so that nothing is prepared only to be overwritten.
  enum class PointStates
  {
    prepared,
    from_checkpoint,
    checked ///< fe2dem --check: set up as a run would, DEM packings generated but not compacted
  };

  inline std::string point_name(const MaterialPointId &id)
  {
    return "cell " + std::to_string(id.cell) + ", q " + std::to_string(id.q);
  }

  struct MaterialPointIdHash
  {
    std::size_t operator()(const MaterialPointId &id) const noexcept
    {
      return std::hash<std::uint64_t>()(id.cell * 1000003u + id.q);
    }
  };

  enum class MaterialStatus
  {
    converged,        ///< answer to the tolerances of the material
    not_converged,    ///< an answer, but the material's own iteration or relaxation hit its cap
    failed            ///< no usable answer: the macro step has to be cut back
  };

  /// What the macro solver sends and what it needs back (MaterialEvaluator::set_kinematics).
  enum class Kinematics
  {
    small_strain, ///< in: the small strain eps; out: the Cauchy stress and d sigma / d eps
    finite_strain ///< in: the displacement gradient H = F - I (full); out: the first Piola-Kirchhoff
                  ///< stress P = J sigma F^-T and A_iJkL = d P_iJ / d F_kL (no minor symmetry)
  };

  template <int dim>
  struct MaterialRequest
  {
    MaterialPointId id;
    Tensor2<dim>    strain{}; ///< total small strain from the initial state, or H = F - I (finite strain)
  };

  template <int dim>
  struct MaterialResponse
  {
    Tensor2<dim>   stress{};  ///< Cauchy stress, or P (finite strain)
    Tensor4<dim>   tangent{}; ///< filled when the evaluation asked for it
    MaterialStatus status = MaterialStatus::converged;
    std::string    message;   ///< why, when the status is not converged
  };

  /// The answer of one material point (the unit a pool distributes, coupling/point_pool.h).
  template <int dim>
  struct PointAnswer
  {
    Tensor2<dim>   stress{};
    MaterialStatus status = MaterialStatus::converged;
    std::string    message;
    double         work = 0; ///< e.g. DEM steps
    bool           apart = false; ///< a DEM packing that came apart (counted as points_apart)
    bool           stress_free = false; ///< apart and answered sigma = 0 with a zero tangent, unprobed
  };

  /// Collective in distributed implementations: every rank calls every member in the same order.
  template <int dim>
  class MaterialEvaluator
  {
  public:
    virtual ~MaterialEvaluator() = default;

    virtual std::string name() const = 0;
    /// Called before setup: what requests and responses hold (Kinematics). A material without a
    /// finite-strain form refuses it (base::InputError).
    void       set_kinematics(Kinematics kinematics)
    {
      accept_kinematics(kinematics);
      kinematics_ = kinematics;
    }
    Kinematics kinematics() const { return kinematics_; }
    /// Before setup, for materials whose parameters vary in space: the points' positions (x, y, z; z = 0
    /// in 2D) in the order of setup's local_points. The others ignore them.
    virtual void set_point_positions(const std::vector<std::array<double, 3>> &positions) { (void)positions; }
    /// The material points held on this rank's cells; called once before anything else.
    virtual void setup(const std::vector<MaterialPointId> &local_points) = 0;
    /// Trial state of each point for its strain, from the point's last committed state.
    virtual void evaluate(const std::vector<MaterialRequest<dim>> &requests, bool need_tangent,
                          std::vector<MaterialResponse<dim>> &responses) = 0;
    /// The next evaluation with a tangent computes every point's tangent afresh at the requested strain,
    /// whatever reuse the material's tangent strategy allows (modified Newton: one per load step).
    /// Materials whose tangents are always current ignore it.
    virtual void refresh_tangents() {}
    /// The last evaluated trial of every point becomes its converged state.
    virtual void commit() = 0;
    /// Every point returns to its last committed state.
    virtual void rollback() = 0;

    /// Scalar fields of the committed state for the output (names and one row per point).
    virtual std::vector<std::string> diagnostic_names() const { return {}; }
    virtual void diagnostics(const std::vector<MaterialPointId> &points, std::vector<double> &values) const
    {
      values.clear();
      (void)points;
    }

    /// Checkpoint and restart: the points whose committed state this rank holds (after setup), that
    /// state as bytes, and loading it back into a set-up evaluator with any number of ranks. A
    /// stateless material holds none.
    virtual std::vector<MaterialPointId> held_points() const { return {}; }
    virtual std::vector<char>            save_point(const MaterialPointId &id) const
    {
      (void)id;
      return {};
    }
    virtual void load_point(const MaterialPointId &id, const std::vector<char> &bytes)
    {
      (void)id;
      (void)bytes;
    }
    /// After load_point: the parameters that the loaded states carry and that differ from the ones this
    /// evaluator was set up with (the prm's), named with both values, for the first held point that
    /// differs; empty when none does.
    virtual std::string loaded_parameter_differences() const { return {}; }

    /// Seconds this rank spent evaluating material points since setup (0: not measured), for the
    /// per-rank work summary at the end of a run.
    virtual double work_seconds() const { return 0; }

    /// Figures of the work done since the previous call (DEM steps, wall time, tangent noise), for
    /// history.csv and the progress line; the same names on every call and every rank.
    virtual std::vector<std::pair<std::string, double>> step_statistics() { return {}; }

  protected:
    /// Throws base::InputError when the material cannot work with these kinematics; the default has
    /// small strain only.
    virtual void accept_kinematics(Kinematics kinematics)
    {
      if (kinematics != Kinematics::small_strain)
        throw base::InputError("Finite element/kinematics = finite strain: the material '" + name() +
                               "' has no finite-strain form");
    }

  private:
    Kinematics kinematics_ = Kinematics::small_strain;
  };
} // namespace fe2dem::coupling
