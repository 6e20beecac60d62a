// Small-strain quasistatic equilibrium on deal.II (the shape of step-18/step-40/step-44): a
// parallel::distributed::Triangulation, FESystem of FE_Q, Trilinos linear algebra, Newton with a
// backtracking line search and load stepping with cutback and growth. The material is seen only
// through coupling::MaterialEvaluator. This header has no deal.II include: the app and the tests
// compile without the FE headers.
#pragma once

#include <fe2dem/coupling/material.h>
#include <fe2dem/macro/parameters.h>

#include <mpi.h>

#include <map>
#include <string>
#include <vector>

namespace fe2dem::macro
{
  struct StepRecord
  {
    unsigned int        step = 0;
    double              time = 0;
    unsigned int        iterations = 0; ///< linear solves of the converged attempt
    unsigned int        cutbacks   = 0; ///< failed attempts before it
    std::vector<double> residuals;      ///< |R| after each Newton update of the converged attempt
    bool                stagnated = false; ///< accepted at the noise floor (Newton/stagnation tolerance)
    unsigned int        tangent_refreshes = 0; ///< Newton/refresh tangent after a poor correction, converged attempt
  };

  struct RunSummary
  {
    bool                     completed = false;
    std::string              message;   ///< why the run stopped early
    std::vector<StepRecord>  steps;     ///< of this run (after the restart step when restarted)
    unsigned int             last_step = 0; ///< number of the last converged step
    std::string              checkpoint;    ///< the last checkpoint written (empty: none)
    double                   final_time = 0;
    unsigned long long       n_dofs = 0, n_cells = 0, n_material_points = 0;
    std::vector<double>      average_stress, average_strain; ///< dim x dim, volume averages at the end
    std::vector<double>      min_stress, max_stress;         ///< dim x dim, over all material points
    std::map<int, std::vector<double>> reactions;            ///< Dirichlet boundary id -> force on the body
    double                   error_l2 = -1, error_h1 = -1;   ///< vs Verification/exact displacement (-1: none)
    double                   exact_l2_norm = -1;             ///< |u_exact|_L2, to make the error relative
  };

  /// Where a run continues from (fe2dem case.prm --restart FILE [--accept-checkpoint-parameters]).
  struct Restart
  {
    std::string file; ///< empty: a run from the start
    /// DEM RVE states whose contact-law or integration parameters differ from the prm's: refused
    /// (naming them) unless this is set; then they go on with the checkpoint's, and the log says which.
    bool accept_checkpoint_parameters = false;

    Restart() = default;
    Restart(std::string checkpoint, bool accept = false)
      : file(std::move(checkpoint))
      , accept_checkpoint_parameters(accept)
    {}
  };

  /// Runs the loading of the prm on `communicator` (collective). Throws base::InputError for bad
  /// input found while setting up (an unknown boundary id, an unparsable expression, an unreadable
  /// mesh or checkpoint). A step that cannot be completed ends the run with summary.completed = false,
  /// the message, and the last converged state written out. With `restart.file` (a checkpoint of
  /// the same mesh and material, written with any number of ranks) the run continues from its step.
  template <int dim>
  RunSummary run_quasistatic(const Parameters &parameters, coupling::MaterialEvaluator<dim> &material,
                             MPI_Comm communicator, const Restart &restart = {});

  /// fe2dem --check: everything a run validates before its first step (collective): the mesh and its
  /// boundary ids, the functions parsed and evaluated at t = 0 and the end time (finite), the material
  /// points set up (a material created with PointStates::checked: DEM packings generated, their critical
  /// time steps checked, not compacted). Throws base::InputError naming the cause.
  template <int dim>
  void check_quasistatic(const Parameters &parameters, coupling::MaterialEvaluator<dim> &material,
                         MPI_Comm communicator);
} // namespace fe2dem::macro
