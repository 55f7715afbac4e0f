// `ledvae evaluate`: the paper's evaluation of a trained model on a split of its dataset (Foti et al. 2023 and the authors' test code),
// distances in mm when the model knows its unit ("units" otherwise):
//  - reconstruction: mean, median and max over meshes of the mean vertex distance (codes: the model's own);
//  - diversity (mean distance between pairs of random samples z ~ N(0, I)), train-set diversity (random
//    disjoint pairs of training meshes), specificity (a sample's distance to its nearest training mesh);
//  - with `vp`, variation predictability (encoder/variation_predictability.h);
//  - with `generation`, MMD-CD, COV, 1-NNA and JSD of as many samples as the split has meshes against
//    them (workflows/generation_scores.h);
//  - with a synthetic population's factors.csv: per region the first canonical correlation between the
//    region's codes and its true factors and the mean |correlation| with its own and every other region's
//    factors; MIG, DCI, and DCI on region blocks.
#pragma once
#include <cstdint>
#include <filesystem>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>
#include "encoder/runtime.h"
#include "encoder/variation_predictability.h"
#include "workflows/generation_scores.h"

namespace ledvae {

struct EvaluateOptions {
  std::filesystem::path model_dir;
  std::string split = "test";      // train, val or test
  std::filesystem::path factors;   // optional factors.csv
  Device device = Device::Cpu;
  // Test-retest: encode every mesh again with N(0, noise^2) on each coordinate (seeded per mesh).
  std::optional<double> retest_noise_mm;
  std::optional<double> mm_per_unit;  // default: the model's
  std::uint64_t seed = 1;
  long long diversity_pairs = 10000;  // the authors' 500 x 20
  int specificity_samples = 100;
  bool generation = false;
  GenerationScoreOptions generation_options;  // points, reference protocol, threads (unit and seed set here)
  bool vp = false;                 // variation predictability
  VpOptions vp_options;            // the paper's protocol by default (seed, threads, device set here)
  int threads = 0;
};

struct RegionFactorCarry {
  std::string region;
  double cca_own = 0, mean_abs_corr_own = 0, mean_abs_corr_other = 0;
};

struct DisentanglementScores {
  double mig = 0;
  double dci_disentanglement = 0, dci_completeness = 0, dci_informativeness = 0;
  double region_disentanglement = 0, region_completeness = 0;  // DCI on region blocks
};

struct EvaluateResult {
  std::string split, unit = "units";
  double mm_per_unit = 1;
  size_t meshes = 0;
  double reconstruction_error = 0;         // mean per-mesh mean vertex distance
  double reconstruction_median = 0, reconstruction_max = 0;
  double mean_distance_to_mean_shape = 0;
  double relative_error = 0;               // reconstruction_error / mean_distance_to_mean_shape
  double diversity = 0, train_diversity = 0, specificity = 0;
  long long diversity_pairs = 0, train_diversity_pairs = 0;
  int specificity_samples = 0;
  std::optional<GenerationScores> generation;
  std::optional<VpResult> vp;
  std::vector<RegionFactorCarry> factors;  // with factors.csv, regions that have factors
  double mean_cca_own = 0, mean_abs_corr_own = 0, mean_abs_corr_other = 0;
  std::optional<DisentanglementScores> disentanglement;
  // With retest_noise_mm: |mu(X + e) - mu(X)| in standard deviations of each code over the split.
  std::optional<double> retest_mean_sd, retest_max_sd;
};

EvaluateResult run_evaluate(const EvaluateOptions& options);
// What --json writes (the keys are the result's names).
nlohmann::json evaluation_json(const EvaluateResult& result);

}  // namespace ledvae
