// The exact stability limit of the leapfrog linearized at a state (issue 29): what the estimate
// DemSystem::critical_time_step is verified against. Dense, O((N (dim + rotations))^3): for tests and
// studies of a few hundred particles, not for runs.
#pragma once

#include <fe2dem/micro/dem_system.h>

namespace fe2dem::micro
{
  /// min over the modes (omega^2, v) of M^-1/2 K M^-1/2 of 2/omega (sqrt(1 + zeta^2) - zeta), K the
  /// stiffness of the touching contacts, all sticking (normal, tangential at the contact point, rolling)
  /// on every particle's translation and rotation, zeta = v^T M^-1/2 C M^-1/2 v / (2 omega) with C the
  /// normal dashpots. Infinite without contacts.
  template <int dim, class Law>
  double linearized_critical_time_step(const DemSystem<dim, Law> &system);
} // namespace fe2dem::micro
