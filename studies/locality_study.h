// `study locality`: does a change in one region move that region's codes and no other's? For each
// region p and each test mesh X (the first `meshes` of the model's test split), X is perturbed on p's
// vertices only, every perturbation multiplied by p's border fade (analysis/geometry/graph.h), so that
// no vertex outside p moves:
//   modes: +-1 sd along each of p's first `modes` natural modes (PCA of p's vertices over the training
//          split, the displacement X - M in xyz);
//   bumps: `bumps` smooth random bumps along the template normals (a Gaussian of half the region's RMS
//          radius around a seeded vertex of p, random sign), scaled to the RMS of the first mode's.
// Each kind of code c (eigenprojection, and mu of a trained model) is taken of X and of the perturbed
// mesh; change[p][w] is the mean over meshes, perturbations and w's kappa components of
// |c_wk(X') - c_wk(X)| / sd_wk, sd the codes' standard deviation over the test split. The off-diagonal
// share is sum_{p != w} change / sum change (0: perfectly local). With mu the agreement of mu with its
// target zhat on the whole test split (analysis/shape/code_agreement.h).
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
#include "encoder/runtime.h"
#include "studies/study_output.h"
#include "workflows/shape_coder.h"

namespace ledvae {

struct LocalityOptions {
  std::filesystem::path model_dir;
  std::vector<CodeKind> codes;  // empty: eigenprojection, and mu when the model is trained
  int modes = 3;                // natural modes per region, each at +1 and -1 sd
  int bumps = 4;                // smooth random bumps per region
  int meshes = 40;              // test meshes perturbed (the first of the test split)
  int fade_hops = 3;            // edges over which a perturbation fades to zero at the region border
  std::uint64_t seed = 1;       // of the bumps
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

// The off-diagonal share of a square matrix of non-negative changes: sum off the diagonal / sum.
double off_diagonal_share(const Eigen::MatrixXd& change);

}  // namespace ledvae
