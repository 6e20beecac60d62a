// fe2dem case.prm [--restart FILE [--accept-checkpoint-parameters]]: a quasistatic macroscale run
// (mpirun -np N fe2dem case.prm), or its continuation from a checkpoint written by an earlier run (any
// number of ranks); DEM parameters that differ from the checkpoint's are refused unless accepted.
// fe2dem --check A.prm [B.prm ...]: parses and validates parameter files without running them.
// Exit codes: 0 done, 1 bad input (named), 2 usage, 3 a load step that could not be completed. An error
// raised on one rank only is printed by that rank and ends every rank through MPI_Abort with its code.
#include <fe2dem/coupling/exchange.h>
#include <fe2dem/coupling/material_parameters.h>
#include <fe2dem/macro/parameters.h>
#include <fe2dem/macro/quasistatic_solver.h>
#include <fe2dem/base/errors.h>
#include "required_entries.h"

#include <deal.II/base/mpi.h>
#include <deal.II/base/parameter_handler.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <tuple>
#include <type_traits>

namespace
{
  using namespace fe2dem;

  template <int dim>
  int run(const macro::Parameters &p, MPI_Comm comm, bool root, const macro::Restart &restart)
  {
    // a restart loads every state from the checkpoint: no RVE preparation to throw away
    auto material = p.material.create<dim>(comm, restart.file.empty() ? coupling::PointStates::prepared
                                                                      : coupling::PointStates::from_checkpoint);
    const auto summary  = macro::run_quasistatic<dim>(p, *material, comm, restart);
    if (root && !summary.checkpoint.empty())
      std::printf("fe2dem: checkpoint of step %u in %s (continue with --restart)\n", summary.last_step,
                  summary.checkpoint.c_str());
    if (!summary.completed)
      {
        if (root)
          std::fprintf(stderr, "fe2dem: stopped: %s\n", summary.message.c_str());
        return 3;
      }
    if (root)
      {
        std::printf("fe2dem: done, %u steps to t = %g; output in %s/ (history.csv, newton.csv%s)\n", summary.last_step,
                    summary.final_time, p.output.folder.c_str(), p.output.write_fields ? ", solution.pvd" : "");
        if (summary.error_l2 >= 0)
          std::printf("fe2dem: displacement error vs Verification/exact displacement: L2 %.6e (relative %.6e), H1 "
                      "seminorm %.6e\n",
                      summary.error_l2, summary.error_l2 / std::max(summary.exact_l2_norm, 1e-300), summary.error_h1);
      }
    return 0;
  }

  /// Parses and validates one parameter file; the error (named as in a run) goes to stderr.
  bool check(const char *path, MPI_Comm comm, bool root)
  {
    dealii::ParameterHandler prm;
    macro::Parameters::declare(prm);
    try
      {
        if (!std::ifstream(path))
          throw base::InputError(std::string("cannot open the parameter file '") + path + "'");
        prm.parse_input(path);
        apps::require_case_entries(prm);
        macro::Parameters p;
        p.parse(prm);
        // what a run validates before its first step, DEM packings generated but not compacted
        const auto set_up = [&](auto dim) {
          auto material = p.material.create<dim.value>(comm, coupling::PointStates::checked);
          macro::check_quasistatic<dim.value>(p, *material, comm);
        };
        if (p.dimension == 2)
          set_up(std::integral_constant<int, 2>{});
        else
          set_up(std::integral_constant<int, 3>{});
        if (root)
          std::printf("%s: ok (%dD, material %s)\n", path, p.dimension, p.material.model.c_str());
        return true;
      }
    catch (const dealii::ExceptionBase &e)
      {
        std::ostringstream info;
        e.print_info(info);
        if (root)
          std::fprintf(stderr, "fe2dem: error in the parameter file %s:\n%s\n", path, info.str().c_str());
      }
    catch (const std::exception &e)
      {
        if (root)
          std::fprintf(stderr, "fe2dem: error in %s: %s\n", path, e.what());
      }
    return false;
  }
} // namespace

int main(int argc, char **argv)
{
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  const MPI_Comm                           comm = MPI_COMM_WORLD;
  const bool                               root = dealii::Utilities::MPI::this_mpi_process(comm) == 0;
  dealii::ParameterHandler                 prm;
  macro::Parameters::declare(prm);
  if (argc == 2 && std::string(argv[1]) == "--print-parameters")
    {
      if (root)
        prm.print_parameters(std::cout, dealii::ParameterHandler::PRM);
      return 0;
    }
  if (argc >= 2 && std::string(argv[1]) == "--check")
    {
      bool all_ok = argc > 2;
      for (int k = 2; k < argc; ++k)
        all_ok = check(argv[k], comm, root) && all_ok;
      if (argc == 2 && root)
        std::fprintf(stderr, "usage: fe2dem --check A.prm [B.prm ...]\n");
      return argc == 2 ? 2 : all_ok ? 0 : 1;
    }
  macro::Restart restart;
  if ((argc == 4 || argc == 5) && std::string(argv[2]) == "--restart")
    restart = macro::Restart(argv[3], argc == 5);
  if (argc == 5 && std::string(argv[4]) != "--accept-checkpoint-parameters")
    restart.file.clear();
  if (restart.file.empty() && (argc != 2 || argv[1][0] == '-'))
    {
      if (root)
        std::fprintf(stderr, "usage: fe2dem case.prm [--restart CHECKPOINT.h5 [--accept-checkpoint-parameters]] | "
                             "--check A.prm [B.prm ...] | --print-parameters\n");
      return 2;
    }
  // Errors raised on one rank only end every rank (coupling::every_rank_error): a communicator kept for it.
  MPI_Comm verdict;
  MPI_Comm_dup(comm, &verdict);
  int         code = 0;
  std::string error;
  try
    {
      if (!std::ifstream(argv[1]))
        throw base::InputError(std::string("cannot open the parameter file '") + argv[1] + "'");
      if (!restart.file.empty() && !std::ifstream(restart.file))
        throw base::InputError("--restart: cannot open the checkpoint file '" + restart.file + "'");
      prm.parse_input(argv[1]);
      apps::require_case_entries(prm);
      macro::Parameters p;
      p.parse(prm);
      code = p.dimension == 2 ? run<2>(p, comm, root, restart) : run<3>(p, comm, root, restart);
    }
  catch (const dealii::ExceptionBase &e)
    {
      std::ostringstream info;
      e.print_info(info);
      code  = 1;
      error = std::string("fe2dem: error in the parameter file ") + argv[1] + ":\n" + info.str();
    }
  catch (const base::InputError &e)
    {
      code  = 1;
      error = std::string("fe2dem: error in ") + argv[1] + ": " + e.what();
    }
  catch (const std::exception &e)
    {
      code  = 1;
      error = std::string("fe2dem: error: ") + e.what();
    }
  if (!error.empty())
    {
      std::tie(code, error) = coupling::every_rank_error(verdict, code, error);
      if (root)
        std::fprintf(stderr, "%s\n", error.c_str());
    }
  MPI_Comm_free(&verdict);
  return code;
}
