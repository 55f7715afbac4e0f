// A summary's JSON keys listed once for both directions: a type's `fields(T&, const F& f)` calls
// f("key", member) for each, and to_json/from_json pass JsonWriter or JsonReader, so they cannot disagree.
#pragma once
#include <cmath>

#include <nlohmann/json.hpp>

namespace ledvae {

struct JsonWriter {
  nlohmann::json& j;
  template <class T>
  void operator()(const char* key, const T& value) const { j[key] = value; }
};

// Every key must be present (nlohmann's out_of_range names it otherwise). A number written as NaN is
// null in the file (JSON has no NaN) and reads back as NaN.
struct JsonReader {
  const nlohmann::json& j;
  template <class T>
  void operator()(const char* key, T& value) const { j.at(key).get_to(value); }
  void operator()(const char* key, double& value) const {
    const nlohmann::json& v = j.at(key);
    value = v.is_null() ? std::nan("") : v.get<double>();
  }
};

// The writer only reads the members: the const object goes through the same list.
template <class T>
T& for_writing(const T& value) { return const_cast<T&>(value); }

}  // namespace ledvae

// to_json and from_json of a type that is nothing but its fields() (both declared in its header).
#define LEDVAE_JSON_FROM_FIELDS(Type)                                                         \
  void to_json(nlohmann::json& j, const Type& v) { fields(for_writing(v), JsonWriter{j}); } \
  void from_json(const nlohmann::json& j, Type& v) { fields(v, JsonReader{j}); }
