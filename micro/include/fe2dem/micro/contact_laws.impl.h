#pragma once

#include <fe2dem/micro/contact_laws.h>
#include <fe2dem/micro/registry.h>

#include <utility>

namespace fe2dem::micro
{
  namespace internal
  {
    template <class... Laws>
    constexpr bool check_contact_laws(std::tuple<Laws...> *)
    {
      return (check_contact_law<Laws>() && ...);
    }
    static_assert(check_contact_laws(static_cast<ContactLaws *>(nullptr)));

    template <std::size_t k, class Visitor>
    decltype(auto) visit_parameters(const ContactLawParameters &parameters, Visitor &&visitor)
    {
      using Law = std::tuple_element_t<k, ContactLaws>;
      if constexpr (k + 1 < std::tuple_size_v<ContactLaws>)
        if (parameters.index() != k)
          return visit_parameters<k + 1>(parameters, std::forward<Visitor>(visitor));
      return visitor(Law{}, std::get<k>(parameters));
    }
  } // namespace internal

  template <class Visitor>
  decltype(auto) with_contact_law(const std::string &name, Visitor &&visitor)
  {
    return with_registry_row<ContactLaws>(name, "contact law", std::forward<Visitor>(visitor));
  }

  template <class Visitor>
  decltype(auto) with_contact_law(const ContactLawParameters &parameters, Visitor &&visitor)
  {
    return internal::visit_parameters<0>(parameters, std::forward<Visitor>(visitor));
  }

  template <class Law>
  std::string law_parameter_differences(const typename Law::Parameters &a, const typename Law::Parameters &b,
                                        const std::string &label)
  {
    std::string out;
    for (const auto &e : Law::parameter_entries())
      if (!(e.value(a) == e.value(b)))
        out += (out.empty() ? "" : ", ") + std::string(e.name) + " = " + round_trip_string(e.value(a)) + " (" + label +
               ": " + round_trip_string(e.value(b)) + ")";
    return out;
  }
} // namespace fe2dem::micro
