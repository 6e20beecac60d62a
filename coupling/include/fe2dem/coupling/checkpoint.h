// Two-scale checkpoint files: one HDF5 file written by all ranks through MPI-IO (no rank gathers
// the states), under a temporary name and then renamed. Everything is keyed by partition-independent
// ids (cell keys, material-point ids), so a checkpoint is read back with any number of ranks.
// No deal.II header: the macro solver passes plain arrays, and fe2dem-rve reads one point without it.
#pragma once

#include <fe2dem/coupling/material.h>

#include <mpi.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace fe2dem::coupling
{
  constexpr int checkpoint_format_version = 1;

  struct CheckpointData
  {
    // The same on every rank.
    int          dimension = 0;
    unsigned int step      = 0;
    double       time = 0, step_size = 0, wall_time = 0;
    int          n_ranks = 0; ///< of the run that wrote the file
    std::string  material;    ///< MaterialEvaluator::name()
    std::string  output_folder; ///< where the fields listed in pvd_records were written
    std::string  history_header;
    std::vector<std::string>                    history_rows, newton_rows;
    std::vector<std::pair<double, std::string>> pvd_records;
    /// read: MaterialEvaluator::loaded_parameter_differences() of the first rank that has any
    std::string parameter_differences;

    // Active cells: this rank's when writing, every cell of the file when read.
    unsigned int               values_per_cell = 0;      ///< displacement dofs of a cell, in its local order
    unsigned int               coordinates_per_cell = 0; ///< vertices x dim
    std::vector<std::uint64_t> cell_keys;
    std::vector<double>        cell_values, cell_coordinates;
  };

  /// The material as a checkpoint names it: MaterialEvaluator::name(), and ", finite strain" with those
  /// kinematics (a point's committed input is then H = F - I, not a strain).
  template <int dim>
  std::string checkpoint_material_name(const MaterialEvaluator<dim> &material)
  {
    return material.name() + (material.kinematics() == Kinematics::finite_strain ? ", finite strain" : "");
  }

  /// Collective: writes the data and the committed state of every point the material holds.
  template <int dim>
  void write_checkpoint(MPI_Comm comm, const std::string &path, const CheckpointData &local,
                        const MaterialEvaluator<dim> &material);

  /// Collective: reads the replicated data and every cell, and loads the state of every point the
  /// (set-up) material holds on this rank. Throws base::InputError naming the file and the cause
  /// (missing, not a checkpoint, another format version, dimension, material or set of points).
  template <int dim>
  CheckpointData read_checkpoint(MPI_Comm comm, const std::string &path, MaterialEvaluator<dim> &material);

  /// One material point's committed state as the material saved it, read by one process without MPI
  /// (fe2dem-rve starts from it). Throws base::InputError naming the file and the cause.
  struct PointState
  {
    int               dimension = 0;
    unsigned int      step      = 0; ///< the load step the checkpoint was written after
    double            time      = 0;
    std::string       material; ///< MaterialEvaluator::name() of the run that wrote it
    std::vector<char> bytes;
  };
  PointState read_point_state(const std::string &path, const MaterialPointId &id);
} // namespace fe2dem::coupling
