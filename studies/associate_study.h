// `study associate`: per region x variant, the canonical correlation between the region's codes and
// the variant's dosage after regressing the covariates out of both, with Wilks' Lambda, Rao's F and
// its p-value; q-values (Benjamini-Hochberg) across all tests and the Bonferroni threshold for
// regions x variants.
#pragma once
#include <cstddef>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "analysis/core/progress.h"
#include "studies/study_output.h"

namespace ledvae {

struct AssociateOptions {
  std::filesystem::path codes;      // codes CSV: subject column + <region>_<k> columns
  std::filesystem::path genotypes;  // dosage CSV: subject, one column per variant (0..2; empty or NA: missing, mean-imputed)
  std::optional<std::filesystem::path> subjects;  // subjects CSV holding the covariates
  std::vector<std::string> covariates;  // columns of `subjects` (numeric as is, others dummy-coded); need `subjects`
  double alpha = 0.05;  // family-wise level of the Bonferroni threshold over regions x variants
  std::filesystem::path out = "results/associate";
  bool force = false;  // replace `out` if it exists
  int chunk = 4096;    // variants per block of the vectorised computation
  int threads = 0;     // 0: all cores
  std::string command_line;  // provenance, into summary.json
};

// summary.json "top" entries: the strongest tests by p.
struct AssociationHit {
  std::string region, variant;
  double canonical_correlation = 0, p = 1, q = 1;
};
void to_json(nlohmann::json& j, const AssociationHit& h);
void from_json(const nlohmann::json& j, AssociationHit& h);

struct AssociateSummary {
  StudyHeader header;  // the study renders no figures: summary.json has no "figures" key
  std::string codes, genotypes;
  long subjects_analysed = 0;
  std::vector<std::string> covariates;  // the design's column names (dummy levels as name=level)
  std::size_t regions = 0, variants = 0;
  long monomorphic_variants_skipped = 0;
  long long missing_dosages_imputed = 0;
  std::size_t tests = 0;  // regions x polymorphic variants
  double bonferroni_threshold = 0;  // alpha / tests
  long significant_bonferroni = 0;
  long significant_q_0_05 = 0;      // key "significant_q_0.05"
  std::vector<AssociationHit> top;  // up to 20, by increasing p
};
void to_json(nlohmann::json& j, const AssociateSummary& s);
void from_json(const nlohmann::json& j, AssociateSummary& s);

struct AssociateResult {
  AssociateSummary summary;
  std::filesystem::path folder;  // the committed results folder
};

// Writes results.csv (region, variant, canonical_correlation, wilks, f, df1, df2, p, q; variant-major)
// and summary.json into options.out. UsageError for bad options, InputError for bad data (nothing
// written then).
AssociateResult run_associate(const AssociateOptions& options, const Progress& progress);

}  // namespace ledvae
