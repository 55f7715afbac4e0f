// `study signed-distance`: which displacement field (analysis/shape/signed_distance.h) makes the better
// targets for the local eigenprojections. For each variant the study refits a model directory's local
// eigenprojections on its training split (same regions, K, kappa and selection rule) and measures
//   normality:  Shapiro-Wilk (raw p < 0.05, and q < 0.05 after Benjamini-Hochberg) and excess kurtosis
//               of every training component;
//   read-out:   the best linear read-out of the test shapes from the standardised projections
//               (analysis/shape/linear_readout.h), beside a PCA with as many components;
//   retest:     |z(X + e) - z(X)| over test meshes and components, e ~ N(0, noise^2) per coordinate
//               (z in training standard deviations; noise in mm through the model's mm per unit).
// Writes results.csv (one row per variant), components.csv and summary.json.
#pragma once
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "analysis/core/progress.h"
#include "analysis/shape/signed_distance.h"
#include "studies/study_output.h"

namespace ledvae {

struct SignedDistanceStudyOptions {
  std::filesystem::path model_dir;  // prepared model directory (training not needed)
  std::vector<SignedDistance> variants = {SignedDistance::Norm, SignedDistance::Normal, SignedDistance::Xyz};
  double noise_mm = 0.2;               // clinical 3D cameras specify about 0.2 mm vertex noise
  std::optional<double> mm_per_unit;   // default: the model's (model.json), else 1
  std::uint64_t seed = 1;              // of the noise
  std::filesystem::path out = "results/signed-distance";
  bool force = false;
  int threads = 0;
  std::string command_line;
};

struct VariantMeasures {
  std::string variant;
  int components = 0;
  int shapiro_rejections = 0;     // raw p < 0.05
  int shapiro_rejections_q = 0;   // BH q < 0.05
  double max_excess_kurtosis = 0, mean_abs_excess_kurtosis = 0;
  double readout_error = 0;       // relative (÷ mean distance to the mean shape)
  double retest_mean_sd = 0, retest_max_sd = 0;
};

struct SignedDistanceSummary {
  StudyHeader header;
  std::string model;
  int train = 0, test = 0;
  double noise_mm = 0, noise_units = 0, mm_per_unit = 1;
  double pca_readout_error = 0;   // PCA with as many components as each variant
  std::vector<VariantMeasures> variants;
};
void to_json(nlohmann::json& j, const VariantMeasures& v); void from_json(const nlohmann::json& j, VariantMeasures& v);
void to_json(nlohmann::json& j, const SignedDistanceSummary& s); void from_json(const nlohmann::json& j, SignedDistanceSummary& s);

struct SignedDistanceStudyResult {
  std::filesystem::path folder;
  SignedDistanceSummary summary;
};

SignedDistanceStudyResult run_signed_distance_study(const SignedDistanceStudyOptions& options, const Progress& progress);

}  // namespace ledvae
