#pragma once
// An enum's names, written once: a table of (value, name) pairs gives both directions, and
// the parse error lists every known name.
//
//   constexpr EnumNames<Scenario, 3> kScenarioNames = {{{Scenario::kNone, "none"}, ...}};
//   ParseEnum(kScenarioNames, "slip", "scenario");  // Scenario::kSlip
//   EnumName(kScenarioNames, Scenario::kSlip);      // "slip"

#include <array>
#include <cstddef>
#include <string>
#include <utility>

#include "core/error.h"

namespace refold {

template <typename E, std::size_t N>
using EnumNames = std::array<std::pair<E, const char*>, N>;

/// The value named `name`; InputError "unknown WHAT 'NAME' (known: a, b, c)" otherwise.
template <typename E, std::size_t N>
E ParseEnum(const EnumNames<E, N>& names, const std::string& name, const std::string& what) {
  for (const auto& [value, n] : names) {
    if (name == n) return value;
  }
  std::string known;
  for (const auto& entry : names) known += (known.empty() ? "" : ", ") + std::string(entry.second);
  throw InputError("unknown " + what + " '" + name + "' (known: " + known + ")");
}

/// The name of `value` ("?" for a value the table does not hold).
template <typename E, std::size_t N>
std::string EnumName(const EnumNames<E, N>& names, E value) {
  for (const auto& [v, n] : names) {
    if (v == value) return n;
  }
  return "?";
}

}  // namespace refold
