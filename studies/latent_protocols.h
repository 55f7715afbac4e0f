// The paper's latent protocols between two subjects (the paper's interpolation and the authors' latent swapping), made into numbers.
// `study interpolate`: G of 12 codes evenly spaced from z_from to z_to (ends included), and the
// progressive per-region replacement: region by region in model order, the region's codes set to
// z_to's, cumulatively (one column per region). `study swap`: for each region, z_from with that
// region's codes from z_to. A step's displacement is |G(after) - G(before)| per vertex; its in-region
// share is the mean over the replaced region's vertices over the sum of the per-region means (1 when
// only that region moves; chance 1 / regions), as `study traversals` computes it.
// Results: meshes (PLY, template colours), steps.csv / regions.csv, PNG grids (with a display), summary.json.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "encoder/runtime.h"
#include "studies/study_output.h"

namespace ledvae {

struct LatentPairOptions {
  std::filesystem::path model_dir;
  std::string split = "test";    // where the subjects are found
  // Subjects by name; empty: the authors' rule. interpolate: the split's first mesh and the one farthest
  // from it (largest mean squared vertex distance); swap: the split's first two meshes.
  std::string from, to;
  int steps = 12;                // interpolate: codes from z_from to z_to, ends included; >= 2
  std::optional<double> mm_per_unit;  // default: the model's (distances in "units" when unknown)
  std::filesystem::path out;
  int figure_size = 200;         // pixels of one render in the grids, 64..2000
  bool force = false;
  int threads = 0;
  Device device = Device::Cpu;
  std::string command_line;
};

struct RegionStep {
  std::string region;
  double in_region_share = 0;          // of the step's displacement
  double region_mean_displacement = 0; // over the region's vertices
  double target_distance_in_region = 0;// mean distance to G(z_to) over the region's vertices after the step
};

struct LatentPairSummary {
  StudyHeader header;
  std::string model, from, to, unit;
  double mm_per_unit = 1;
  double from_to_distance = 0;          // mean vertex distance between G(z_from) and G(z_to)
  int steps = 0;                        // interpolate
  double chance_share = 0;              // 1 / regions
  double mean_in_region_share = 0;      // over the replacement (or swap) steps
  std::vector<RegionStep> regions;      // model order
};
void to_json(nlohmann::json& j, const LatentPairSummary& s); void from_json(const nlohmann::json& j, LatentPairSummary& s);

using LatentPairResult = StudyResult<LatentPairSummary>;

LatentPairResult run_interpolation(const LatentPairOptions& options);
LatentPairResult run_latent_swap(const LatentPairOptions& options);

}  // namespace ledvae
