// summary.json of `study compare`: its fields to and from JSON (NaN written as null).
#include <cmath>

#include <nlohmann/json.hpp>

#include "studies/compare_study.h"
#include "studies/json_fields.h"

namespace ledvae {

using nlohmann::json;

namespace {
double number_or_nan(const json& j) { return j.is_number() ? j.get<double>() : std::nan(""); }  // NaN is written as null
}  // namespace

void to_json(json& j, const CompareRegionSummary& r) {
  j = {{"region", r.region}, {"p", r.p}, {"q", r.q}, {"permutation_p", r.permutation_p ? json(*r.permutation_p) : json()}};
  if (r.unreliable_registrations) {
    j["unreliable_registrations"] = *r.unreliable_registrations;
    j["registration_unreliable"] = r.registration_unreliable;
  }
}

void from_json(const json& j, CompareRegionSummary& r) {
  r.region = j.at("region").get<std::string>();
  r.p = number_or_nan(j.at("p"));
  r.q = number_or_nan(j.at("q"));
  const json& perm = j.at("permutation_p");
  r.permutation_p = perm.is_null() ? std::nullopt : std::optional<double>(perm.get<double>());
  if (j.contains("unreliable_registrations")) {
    r.unreliable_registrations = j.at("unreliable_registrations").get<int>();
    r.registration_unreliable = j.at("registration_unreliable").get<bool>();
  }
}

namespace {

template <class F> void fields(EffectMapSummary& m, const F& f) {
  f("files", m.files), f("peak_in_region_displacement", m.peak_in_region_displacement), f("max_abs_displacement", m.max_abs_displacement);
}

// The keys every summary has; p_values, unreliable_registration and the model's came later.
template <class F> void fields(CompareSummary& s, const F& f) {
  f("codes", s.codes), f("subjects", s.subjects), f("group", s.group), f("reference", s.reference), f("levels", s.levels),
      f("covariates", s.covariates), f("test", s.test), f("permutations", s.permutations), f("seed", s.seed),
      f("adjustment", s.adjustment), f("regions", s.regions), f("significant_at_q_0.05", s.significant_at_q_0_05);
}

}  // namespace

void to_json(json& j, const EffectMapSummary& m) {
  fields(for_writing(m), JsonWriter{j});
  if (!m.figures.empty()) j["figures"] = m.figures;
}

void from_json(const json& j, EffectMapSummary& m) {
  fields(m, JsonReader{j});
  m.figures = j.value("figures", std::vector<std::string>());
}

void to_json(json& j, const CompareSummary& s) {
  j = s.header;
  fields(for_writing(s), JsonWriter{j});
  j["p_values"] = s.p_values;
  j["unreliable_registration"] = s.unreliable_registration;
  if (!s.model.empty()) {
    j["effect_maps"] = s.effect_maps;
    j["model"] = s.model;
    j["unit"] = s.unit;
    j["mm_per_unit"] = s.mm_per_unit;
  }
}

void from_json(const json& j, CompareSummary& s) {
  s = CompareSummary();
  s.header = j.get<StudyHeader>();
  fields(s, JsonReader{j});
  s.p_values = j.value("p_values", "parametric");
  s.unreliable_registration = j.value("unreliable_registration", std::vector<std::string>());
  s.model = j.value("model", "");
  s.unit = j.value("unit", "units");
  s.mm_per_unit = j.value("mm_per_unit", 1.0);
  s.effect_maps = j.value("effect_maps", std::map<std::string, EffectMapSummary>());
}

}  // namespace ledvae
