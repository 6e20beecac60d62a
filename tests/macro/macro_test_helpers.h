// What the macro tests share: a prm text parsed into the solver's parameters, and the input error a run
// is refused with.
#pragma once

#include <fe2dem/base/errors.h>
#include <fe2dem/macro/parameters.h>
#include <fe2dem/macro/quasistatic_solver.h>

#include <deal.II/base/parameter_handler.h>

#include <string>

namespace fe2dem::testing
{
  inline macro::Parameters parse_prm(const std::string &text)
  {
    dealii::ParameterHandler prm;
    macro::Parameters::declare(prm);
    prm.parse_input_from_string(text);
    macro::Parameters p;
    p.parse(prm);
    return p;
  }

  /// The message of the base::InputError that the run throws; empty when it runs without one.
  template <int dim>
  std::string input_error_of_run(const macro::Parameters &p, coupling::MaterialEvaluator<dim> &material)
  {
    try
      {
        macro::run_quasistatic<dim>(p, material, MPI_COMM_WORLD);
      }
    catch (const base::InputError &e)
      {
        return e.what();
      }
    return {};
  }
} // namespace fe2dem::testing
