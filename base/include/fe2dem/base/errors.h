// What every layer shares for bad input and failed runs (DESIGN.md, "base/"): the two error types,
// the parameter check that names the parameter, and values written so that they read back exactly.
#pragma once

#include <stdexcept>
#include <string>

namespace fe2dem::base
{
  /// Bad user input (a parameter out of range, an unreadable file): the message names the cause.
  class InputError : public std::runtime_error
  {
  public:
    using std::runtime_error::runtime_error;
  };

  /// A simulation that cannot go on (NaN, runaway kinetic energy, cell too thin).
  class SimulationError : public std::runtime_error
  {
  public:
    using std::runtime_error::runtime_error;
  };

  /// Throws InputError naming the parameter, its value and what is allowed.
  void require(bool condition, const std::string &parameter, double value, const std::string &allowed);

  /// x in the fewest of 15, 16 or 17 significant digits that read back as x (for messages naming values).
  std::string round_trip_string(double x);
} // namespace fe2dem::base
