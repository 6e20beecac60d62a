#pragma once

#include <fe2dem/micro/contact_laws.h>

#include <utility>

namespace fe2dem::micro
{
  namespace internal
  {
    template <std::size_t k, class Visitor>
    decltype(auto) visit_law(const std::string &name, Visitor &&visitor)
    {
      using Law = std::tuple_element_t<k, ContactLaws>;
      if (name == Law::name || k + 1 == std::tuple_size_v<ContactLaws>)
        {
          if (name != Law::name)
            throw InputError("unknown contact law '" + name + "': allowed " + contact_law_names());
          return visitor(Law{});
        }
      if constexpr (k + 1 < std::tuple_size_v<ContactLaws>)
        return visit_law<k + 1>(name, std::forward<Visitor>(visitor));
      else
        return visitor(Law{}); // unreachable
    }
  } // namespace internal

  template <class Visitor>
  decltype(auto) with_contact_law(const std::string &name, Visitor &&visitor)
  {
    return internal::visit_law<0>(name, std::forward<Visitor>(visitor));
  }
} // namespace fe2dem::micro
