// One table per enum of the names its options and files use: the parse and the name come from the same
// list, so they cannot disagree. parse_enum's UsageError names the option and every accepted name in order.
#pragma once
#include <cstddef>
#include <string>

#include "analysis/core/errors.h"

namespace ledvae {

template <class E>
struct EnumName {
  E value;
  const char* name;
};

template <class E, std::size_t N>
E parse_enum(const EnumName<E> (&table)[N], const std::string& text, const char* option) {
  for (const EnumName<E>& entry : table)
    if (text == entry.name) return entry.value;
  std::string expected;
  for (std::size_t i = 0; i < N; ++i) expected += std::string(i == 0 ? "" : (i + 1 == N ? " or " : ", ")) + table[i].name;
  throw UsageError(std::string(option) + " '" + text + "': expected " + expected);
}

// The first name of `value` in the table (a value it lacks is a programming error: "?").
template <class E, std::size_t N>
const char* enum_name(const EnumName<E> (&table)[N], E value) {
  for (const EnumName<E>& entry : table)
    if (entry.value == value) return entry.name;
  return "?";
}

}  // namespace ledvae
