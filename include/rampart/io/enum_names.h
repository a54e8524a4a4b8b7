// Names of enum values, table-driven: one table per enum gives both its ToString and its
// parsing, so the two cannot disagree (STYLE.md: enums get ToString and parsing).
#pragma once

#include <cstddef>
#include <string>

namespace rampart::io {

/// One value of an enum and its name.
template <class Enum>
struct EnumName {
  Enum value;
  const char* name;
};

/// The name of `value` in `names`; `unknown` when the table lacks it.
template <class Enum, std::size_t N>
std::string NameOf(Enum value, const EnumName<Enum> (&names)[N], const char* unknown = "unknown") {
  for (const EnumName<Enum>& n : names)
    if (n.value == value) return n.name;
  return unknown;
}

/// The value named `name` in `names`; false, and *value unchanged, when none is.
template <class Enum, std::size_t N>
bool ValueOf(const std::string& name, const EnumName<Enum> (&names)[N], Enum* value) {
  for (const EnumName<Enum>& n : names)
    if (name == n.name) {
      *value = n.value;
      return true;
    }
  return false;
}

}  // namespace rampart::io
