// What every layer shares for bad input and failed runs (DESIGN.md, "base/"): the two error types,
// the parameter check that names the parameter, and values written so that they read back exactly.
#pragma once

#include <iosfwd>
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

  /// x in the fewest of 15, 16 or 17 significant digits that read back as x (for messages naming values,
  /// and for every number a CSV output holds: issue 27, 4).
  std::string round_trip_string(double x);

  /// `os << round_trip(x)` writes round_trip_string(x).
  struct RoundTrip
  {
    double x;
  };
  inline RoundTrip round_trip(double x) { return {x}; }
  std::ostream &operator<<(std::ostream &os, RoundTrip r);
} // namespace fe2dem::base
