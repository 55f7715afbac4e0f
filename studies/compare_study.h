// `study compare`: per region (block of code columns) a group test of the codes — Hotelling's T^2
// for two groups, one-way MANOVA (Pillai, Wilks) for more, the linear model codes ~ group +
// covariates (MANCOVA) with covariates — with label-permutation p-values (Freedman-Lane residuals
// with covariates), q-values across regions, Welch t and Cohen's d per latent, and with a trained
// model the decoded effect maps of each level against the reference: the displacement along the
// template normals between the shapes decoded from the groups' mean codes, in whole and region by
// region (each region's code difference alone).
#pragma once
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "analysis/core/progress.h"
#include "analysis/stats/multiplicity.h"
#include "studies/study_output.h"
#include "encoder/runtime.h"

namespace ledvae {

struct CompareOptions {
  std::filesystem::path codes;     // codes CSV: subject column + <region>_<k> columns
  std::filesystem::path subjects;  // subjects CSV: `subject`, the group column, covariates
  std::string group;               // column of `subjects` holding the group labels
  std::optional<std::string> reference;  // reference level; none: the first level in sorted order
  std::vector<std::string> covariates;   // numeric as is, others dummy-coded: MANCOVA
  long permutations = 9999;              // per region (0: none); p = (b + 1) / (m + 1)
  std::uint64_t seed = 1;                // region b permutes with splitmix64(seed + b)
  bool shrinkage = false;  // Ledoit-Wolf pooled covariance (two groups, no covariates)
  std::optional<std::filesystem::path> model;  // trained model directory: also write effect maps
  std::optional<double> mm_per_unit;  // of the effect maps; default: the model's (model units when unknown)
  std::filesystem::path out = "results/compare";
  bool force = false;  // replace `out` if it exists
  Adjustment adjustment = Adjustment::BenjaminiHochberg;  // across regions (and across latents)
  // register's regions.csv of the subjects' scans: per region, how many of the study's subjects have an
  // unreliable registration there; a region where more than max_unreliable_share of them do is marked
  // and not called significant (its difference may be the registration's, not the anatomy's).
  std::filesystem::path registration_regions;
  double max_unreliable_share = 0.1;
  int threads = 0;             // 0: all cores
  Device device = Device::Cpu;  // cpu or cuda (for the model)
  std::string command_line;    // provenance, into summary.json
};

// One row of results.csv: the test of one region.
struct CompareRegion {
  std::string region;
  int latents = 0;
  std::string test;  // hotelling, hotelling-shrinkage, manova-pillai or mancova-pillai
  double statistic = 0, f = 0, df1 = 0, df2 = 0, p = 1, permutation_p = std::nan("");
  double wilks = std::nan(""), wilks_f = std::nan(""), wilks_p = std::nan(""), shrinkage = 0;
  double q = 1, permutation_q = std::nan("");
  double condition_number = 0;  // of the block's covariance: large values mean near-collinear latents
  int unreliable_registrations = -1;  // subjects whose registration is unreliable in the region (-1: not known)
  bool registration_unreliable = false;  // more than max_unreliable_share of the subjects
};

// summary.json "regions" entries.
struct CompareRegionSummary {
  std::string region;
  double p = 1, q = 1;
  std::optional<double> permutation_p;  // none (null) without permutations
  std::optional<int> unreliable_registrations;  // with registration_regions (key absent without)
  bool registration_unreliable = false;
};
void to_json(nlohmann::json& j, const CompareRegionSummary& r); void from_json(const nlohmann::json& j, CompareRegionSummary& r);

// summary.json "effect_maps" entries: one level against the reference, decoded through the model.
struct EffectMapSummary {
  std::vector<std::string> files;  // effect_<level>.ply, effect_<level>.csv
  std::map<std::string, double> peak_in_region_displacement;  // region -> max |d| of its own part, in it
  double max_abs_displacement = 0;   // of the whole difference (in the summary's unit)
  std::vector<std::string> figures;  // empty (no key): rendered none
};
void to_json(nlohmann::json& j, const EffectMapSummary& m); void from_json(const nlohmann::json& j, EffectMapSummary& m);

struct CompareSummary {
  StudyHeader header;
  std::string codes, subjects, group, reference;
  std::map<std::string, int> levels;  // level -> subjects
  std::vector<std::string> covariates;  // the design's column names (dummy levels as name=level)
  std::string test;
  long permutations = 0;
  std::uint64_t seed = 1;
  std::string adjustment;  // bh, by, holm or bonferroni
  // "parametric" (F), or "permutation" with shrinkage, where the F distribution does not hold and the
  // p (and q) columns are the permutation p-values.
  std::string p_values = "parametric";
  std::vector<CompareRegionSummary> regions;
  std::vector<std::string> significant_at_q_0_05;  // key "significant_at_q_0.05"; never a region with unreliable registration
  std::vector<std::string> unreliable_registration;  // regions marked unreliable (with registration_regions)
  std::string model;  // absolute model directory; empty: no model, and no "model"/"effect_maps"/"unit" keys
  std::string unit = "units";  // of the effect maps: "mm" when the model knows its unit
  double mm_per_unit = 1;
  std::map<std::string, EffectMapSummary> effect_maps;  // level -> map
};
void to_json(nlohmann::json& j, const CompareSummary& s); void from_json(const nlohmann::json& j, CompareSummary& s);

struct CompareResult {
  CompareSummary summary;
  std::vector<CompareRegion> regions;  // in the order of the code blocks, as results.csv
  std::filesystem::path folder;        // the committed results folder
};

// Writes results.csv, latents.csv, summary.json, minus_log10_q.png and with a model
// effect_<level>.{ply,csv,png} and effect_<level>_regions.png into options.out.
// UsageError for bad options, InputError for bad data (nothing written then).
CompareResult run_compare(const CompareOptions& options);

}  // namespace ledvae
