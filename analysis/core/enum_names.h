// One table per enum of the names its options and files use: the parse and the name come from the same
// list, so they cannot disagree. parse_enum's UsageError names the option and every accepted name in order.
#pragma once
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "analysis/core/errors.h"

namespace ledvae {

template <class E>
struct EnumName {
  E value;
  const char* name;
};

// "a", "a or b", "a, b or c": the accepted names of a choice, in order.
inline std::string or_list(const std::vector<const char*>& names) {
  std::string list;
  for (std::size_t i = 0; i < names.size(); ++i) list += std::string(i == 0 ? "" : (i + 1 == names.size() ? " or " : ", ")) + names[i];
  return list;
}

// The value named `text`, or none (for readers of files, whose errors name the file and line).
template <class E, std::size_t N>
std::optional<E> find_enum(const EnumName<E> (&table)[N], const std::string& text) {
  for (const EnumName<E>& entry : table)
    if (text == entry.name) return entry.value;
  return std::nullopt;
}

template <class E, std::size_t N>
E parse_enum(const EnumName<E> (&table)[N], const std::string& text, const char* option) {
  if (const std::optional<E> value = find_enum(table, text)) return *value;
  std::vector<const char*> names;
  for (const EnumName<E>& entry : table) names.push_back(entry.name);
  throw UsageError(std::string(option) + " '" + text + "': expected " + or_list(names));
}

// The first name of `value` in the table (a value it lacks is a programming error: "?").
template <class E, std::size_t N>
const char* enum_name(const EnumName<E> (&table)[N], E value) {
  for (const EnumName<E>& entry : table)
    if (entry.value == value) return entry.name;
  return "?";
}

}  // namespace ledvae
