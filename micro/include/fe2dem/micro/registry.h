// A registry is a std::tuple of structs, each with a static `name`: contact laws (contact_laws.h) and
// loading programs (loading_program.h). A row is chosen by its name in the prm.
#pragma once

#include <fe2dem/micro/types.h>

#include <string>
#include <tuple>
#include <utility>

namespace fe2dem::micro
{
  /// "a|b|c": the names of the rows, for prm selections and messages.
  template <class Registry>
  std::string registry_names()
  {
    std::string names;
    std::apply([&](auto... row) { ((names += (names.empty() ? "" : "|") + std::string(decltype(row)::name)), ...); },
               Registry{});
    return names;
  }

  namespace internal
  {
    template <class Registry, std::size_t k, class Visitor>
    decltype(auto) visit_row(const std::string &name, const std::string &what, Visitor &&visitor)
    {
      using Row = std::tuple_element_t<k, Registry>;
      if (name == Row::name || k + 1 == std::tuple_size_v<Registry>)
        {
          if (name != Row::name)
            throw InputError("unknown " + what + " '" + name + "': allowed " + registry_names<Registry>());
          return visitor(Row{});
        }
      if constexpr (k + 1 < std::tuple_size_v<Registry>)
        return visit_row<Registry, k + 1>(name, what, std::forward<Visitor>(visitor));
      else
        return visitor(Row{}); // unreachable
    }
  } // namespace internal

  /// Calls visitor(Row{}) for the row named `name`; throws InputError ("unknown WHAT 'name': allowed
  /// ...") otherwise.
  template <class Registry, class Visitor>
  decltype(auto) with_registry_row(const std::string &name, const std::string &what, Visitor &&visitor)
  {
    return internal::visit_row<Registry, 0>(name, what, std::forward<Visitor>(visitor));
  }
} // namespace fe2dem::micro
