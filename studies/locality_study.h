// `study locality`: does a change in one region move that region's codes and no other's? The perturbations
// and the change matrix of analysis/shape/code_locality.h, on the model's test split (the first `meshes`
// perturbed, the sd over the whole split), for each kind of code (eigenprojection, and mu of a trained
// model). The off-diagonal share is sum_{p != w} change / sum change (0: perfectly local). With mu the
// agreement of mu with its target zhat on the whole test split (analysis/shape/code_agreement.h).
// Results folder: matrix_<kind>.csv (perturbed region x code region), results.csv (per kind and
// region), agreement.csv (with mu), locality_<kind>.png heat maps (with a display), summary.json.
#pragma once
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis/core/progress.h"
#include "analysis/shape/code_agreement.h"
#include "analysis/shape/code_locality.h"
#include "encoder/runtime.h"
#include "studies/study_output.h"
#include "workflows/shape_coder.h"

namespace ledvae {

struct LocalityOptions : LocalityProbe {  // the perturbations (analysis/shape/code_locality.h)
  std::filesystem::path model_dir;
  std::vector<CodeKind> codes;  // empty: eigenprojection, and mu when the model is trained
  std::filesystem::path out = "results/locality";
  bool force = false;
  int threads = 0;
  Device device = Device::Cpu;
  std::string command_line;
};

struct LocalityCodes {
  std::string codes;             // mu or eigenprojection
  double off_diagonal_share = 0;
  double mean_own_change = 0;    // mean of the diagonal, code sd
  double largest_leak = 0;       // largest off-diagonal entry, code sd
  std::string largest_leak_from, largest_leak_to;  // its perturbed region and code region
};

struct LocalitySummary {
  StudyHeader header;
  std::string model, arch;       // arch empty for a model that is not trained
  std::string encoder;           // the network of mu (encoder/encoder_kind.h); empty without one
  int meshes = 0, perturbations_per_region = 0, modes = 0, bumps = 0, fade_hops = 0;
  std::vector<LocalityCodes> codes;
  std::vector<RegionAgreement> agreement;  // mu against zhat on the test split; empty without mu
  double smallest_agreement = 0;           // with mu only
};
void to_json(nlohmann::json& j, const LocalitySummary& s); void from_json(const nlohmann::json& j, LocalitySummary& s);

struct LocalityResult {
  std::filesystem::path folder;
  LocalitySummary summary;
  std::vector<std::string> regions;
  std::vector<Eigen::MatrixXd> change;  // per kind of summary.codes: regions x regions
};

LocalityResult run_locality_study(const LocalityOptions& options);

}  // namespace ledvae
