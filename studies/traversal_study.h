// `study traversals`: the paper's qualitative disentanglement check (Foti et al., CGF 2023, latent
// traversals) made into numbers. For every latent i, G(+r e_i) and G(-r e_i) from the zero code; the
// per-vertex distance between the two (mm when the model knows its unit); the latents x regions matrix of its mean over each region's
// vertices; and the share of a latent's total (sum over regions of the mean distances) that falls in
// the region owning its latent slice. With the population's true factors, the traversal displacement
// is regressed on the factors' displacement fields (fitted on the model's training meshes).
// Results folder: results.csv, matrix.csv, distances.npy (latents x vertices, float32),
// factor_moves.csv (with factors), traversal_<region>.png and traversal_distances.png (with a
// display), summary.json (TraversalSummary).
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "analysis/core/progress.h"
#include "studies/study_output.h"
#include "encoder/runtime.h"

namespace ledvae {

struct TraversalOptions {
  std::filesystem::path model_dir;
  double range = 3.0;              // traverse each latent from -range to +range (code units); > 0
  std::optional<double> mm_per_unit;  // default: the model's; distances in model units when unknown
  std::filesystem::path out = "results/traversals";
  // factors.csv of the population the model was trained on (ledvae synth); empty: no factor regression.
  std::filesystem::path factors;
  int figure_size = 220;           // pixels of one render in the per-region grids, 64..2000
  bool force = false;              // replace `out` if it exists
  int threads = 0;                 // LibTorch threads (0: all cores)
  Device device = Device::Cpu;
  std::string command_line;        // for provenance
};

struct TraversalSummary {
  StudyHeader header;
  std::string model;               // absolute, normalised
  std::string arch;                // model.json's training.arch; empty (and not written) when absent
  double range = 0;
  std::string unit;                // of every distance written: "mm", or "units" when the model does not know its unit
  double mm_per_unit = 1;
  int latents = 0;
  double mean_own_region_distance = 0;  // mean over latents of the own region's mean distance
  double chance_share = 0;         // 1 / regions
  double mean_in_region_share = 0;
  std::string factors;             // absolute factors.csv; empty (and not written) without factors
  std::optional<double> mean_own_region_factor_share;  // with factors only
  std::map<std::string, double> in_region_share_by_region;  // mean over the region's latents
};
void to_json(nlohmann::json& j, const TraversalSummary& s); void from_json(const nlohmann::json& j, TraversalSummary& s);

// With factors: the least-squares change of the true factors that the latent's traversal displacement
// corresponds to (its row of factor_moves.csv) and results.csv's factor columns.
struct LatentFactorMove {
  Eigen::VectorXd change;          // per factor, from -range to +range
  std::string most_moved_factor;
  double its_change = 0, its_share = 0;  // the change of that factor, and its share of the sum of squares
  double own_region_factor_share = 0;    // share of the sum of squares in the own region's factors
};

// One latent's row of results.csv.
struct LatentTraversal {
  std::string latent, region;      // e.g. nose_2, nose
  double own_region_mean_distance = 0, sum_of_region_means = 0, in_region_share = 0;
  std::string most_moved_region;
  double max_distance = 0;
  std::optional<LatentFactorMove> factors;
};

struct TraversalResult {
  TraversalSummary summary;
  std::vector<std::string> regions;               // model region order
  std::vector<LatentTraversal> latents;           // model latent order
  Eigen::MatrixXd matrix;                         // latents x regions: mean distance per region (matrix.csv)
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> distances;  // latents x vertices
  std::vector<std::string> factor_names;          // empty without factors
  std::filesystem::path folder;                   // the committed results folder
};

// UsageError for a bad option value (range, figure_size); InputError for bad data (an existing out
// without force, the model, the factors and the training split's meshes).
TraversalResult run_traversals(const TraversalOptions& options);

}  // namespace ledvae
