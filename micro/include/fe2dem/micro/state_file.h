// Full state of a DemSystem in HDF5: cell, particles (positions, velocities, spins, radii, masses),
// Verlet rows with their tangential-spring histories, law and integration parameters, step counters
// and energy bookkeeping, with a format version. Continuing after a load is bitwise identical to
// never having stopped. The file is written under a temporary name and renamed.
#pragma once

#include <fe2dem/micro/dem_system.h>

#include <string>

namespace fe2dem::micro
{
  constexpr int state_format_version = 1;

  template <int dim, class Law>
  void save_state(const std::string &path, const DemSystem<dim, Law> &system);

  /// Loads into a system of the same dimension and law (both are checked against the file).
  template <int dim, class Law>
  void load_state(const std::string &path, DemSystem<dim, Law> &system);
} // namespace fe2dem::micro
