#include "solver_run.impl.h"

namespace fe2dem::macro
{
  template RunSummary run_quasistatic<3>(const Parameters &, coupling::MaterialEvaluator<3> &, MPI_Comm,
                                                const Restart &);
  template void check_quasistatic<3>(const Parameters &, coupling::MaterialEvaluator<3> &, MPI_Comm);
}
