#include <fe2dem/base/errors.h>

#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace fe2dem::base
{
  void require(bool condition, const std::string &parameter, double value, const std::string &allowed)
  {
    if (condition)
      return;
    std::ostringstream msg;
    msg << "invalid value " << value << " for parameter '" << parameter << "': allowed " << allowed;
    throw InputError(msg.str());
  }

  std::string round_trip_string(double x)
  {
    char buffer[32];
    for (int digits = 15; digits <= 17; ++digits)
      {
        std::snprintf(buffer, sizeof buffer, "%.*g", digits, x);
        if (std::strtod(buffer, nullptr) == x)
          break;
      }
    return buffer;
  }

  std::ostream &operator<<(std::ostream &os, RoundTrip r) { return os << round_trip_string(r.x); }
} // namespace fe2dem::base
