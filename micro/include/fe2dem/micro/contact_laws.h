// The registry of contact laws. Adding a law = one header in laws/ (the contract: contact_law.h) and one
// row in FE2DEM_CONTACT_LAWS below; the engine's instantiations, the prm entries and selections of
// fe2dem and fe2dem-rve, the material factory and the state files all follow from this list.
#pragma once

#include <fe2dem/micro/contact_law.h>
#include <fe2dem/micro/laws/hertz_mindlin.h>
#include <fe2dem/micro/laws/linear_spring_dashpot.h>

#include <string>
#include <tuple>
#include <variant>

namespace dealii
{
  class ParameterHandler;
}

/// The rows: ROW(Law, args...) for every law, in the order of the prm selections.
#define FE2DEM_CONTACT_LAWS(ROW, ...) ROW(LinearSpringDashpot, __VA_ARGS__) ROW(HertzMindlin, __VA_ARGS__)

namespace fe2dem::micro
{
  namespace internal
  {
    template <class Tuple>
    struct DropFirst;
    template <class First, class... Rest>
    struct DropFirst<std::tuple<First, Rest...>>
    {
      using type = std::tuple<Rest...>;
    };
    template <class... Laws>
    struct ParametersOf
    {
      using type = std::variant<typename Laws::Parameters...>;
    };
    template <class... Laws>
    struct ParametersOf<std::tuple<Laws...>> : ParametersOf<Laws...>
    {};
  } // namespace internal

#define FE2DEM_LAW_AFTER_COMMA(Law, ...) , Law
  /// The laws as a type list, from the rows.
  using ContactLaws = typename internal::DropFirst<std::tuple<void FE2DEM_CONTACT_LAWS(FE2DEM_LAW_AFTER_COMMA, )>>::type;
#undef FE2DEM_LAW_AFTER_COMMA

  /// The parameters of one law of the registry (which one: the variant's index into ContactLaws).
  using ContactLawParameters = typename internal::ParametersOf<ContactLaws>::type;

  /// Calls visitor(Law{}) for the law whose name matches; throws InputError listing the names otherwise.
  template <class Visitor>
  decltype(auto) with_contact_law(const std::string &name, Visitor &&visitor);

  /// Calls visitor(Law{}, parameters) with the law whose parameters the variant holds.
  template <class Visitor>
  decltype(auto) with_contact_law(const ContactLawParameters &parameters, Visitor &&visitor);

  std::string contact_law_names(); ///< "linear|hertz mindlin", for prm patterns and messages
  /// The name of the law whose parameters the variant holds.
  std::string contact_law_name(const ContactLawParameters &parameters);

  // prm side (micro/src/parameters.cc, the one micro/ file that sees deal.II):
  /// Declares, in the current subsection, one subsection per law (its prm_subsection) with its entries.
  void declare_contact_laws(dealii::ParameterHandler &prm);
  /// Parses and validates the subsection of the law named `name` (throws InputError for an unknown name).
  ContactLawParameters parse_contact_law(dealii::ParameterHandler &prm, const std::string &name);

  /// The entries in which two parameter sets of one law differ, "name = a (label: b)" each, comma-
  /// separated in round-trip precision; empty when they are the same.
  template <class Law>
  std::string law_parameter_differences(const typename Law::Parameters &a, const typename Law::Parameters &b,
                                        const std::string &label);
} // namespace fe2dem::micro

#include <fe2dem/micro/contact_laws.impl.h>
