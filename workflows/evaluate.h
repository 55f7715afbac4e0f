// `ledvae evaluate`: reconstruction error of a trained model on a split of its dataset, and, with a
// synthetic population's factors.csv, how the codes carry the true factors: per region the first
// canonical correlation between mu_w and w's true factors, and the mean |correlation| of mu_w with
// its own and with every other region's factors.
#pragma once
#include <cstdint>
#include <filesystem>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>
#include "encoder/runtime.h"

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
};

struct RegionFactorCarry {
  std::string region;
  double cca_own = 0, mean_abs_corr_own = 0, mean_abs_corr_other = 0;
};

struct EvaluateResult {
  std::string split;
  size_t meshes = 0;
  double reconstruction_error = 0;         // mean per-mesh mean vertex distance, template units
  double mean_distance_to_mean_shape = 0;
  double relative_error = 0;               // the ratio of the two
  std::vector<RegionFactorCarry> factors;  // with factors.csv, regions that have factors
  double mean_cca_own = 0, mean_abs_corr_own = 0, mean_abs_corr_other = 0;
  // With retest_noise_mm: |mu(X + e) - mu(X)| in standard deviations of each code over the split.
  std::optional<double> retest_mean_sd, retest_max_sd;
};

EvaluateResult run_evaluate(const EvaluateOptions& options);
// What --json writes (the keys are the result's names).
nlohmann::json evaluation_json(const EvaluateResult& result);

}  // namespace ledvae
