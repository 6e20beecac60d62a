// The entries that define a case (declared with has_to_be_set): a parameter file that leaves any of
// them out is refused, so that an empty or truncated file never runs the defaults (issue 28, 3).
#pragma once

#include <fe2dem/base/errors.h>

#include <deal.II/base/parameter_handler.h>

#include <string>

namespace fe2dem::apps
{
  /// Throws InputError naming the required entries that the parsed file does not set.
  inline void require_case_entries(const dealii::ParameterHandler &prm)
  {
    std::string missing;
    for (const std::string &mangled : prm.get_entries_wrongly_not_set())
      {
        // deal.II's paths: '.' between subsections, other characters than [a-zA-Z0-9] as _XX (hex)
        std::string entry;
        for (std::size_t k = 0; k < mangled.size(); ++k)
          if (mangled[k] == '.')
            entry += '/';
          else if (mangled[k] == '_' && k + 2 < mangled.size())
            entry += static_cast<char>(std::stoi(mangled.substr(k + 1, 2), nullptr, 16)), k += 2;
          else
            entry += mangled[k];
        missing += (missing.empty() ? "'" : ", '") + entry + "'";
      }
    if (!missing.empty())
      throw base::InputError("the parameter file does not set " + missing +
                             ": these define the case and must be set (an empty or truncated file?)");
  }
} // namespace fe2dem::apps
