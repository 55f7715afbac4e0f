// Generation metrics of a set of generated meshes against reference meshes, all in one template's
// correspondence (same vertex count): point clouds sampled from the vertices, Chamfer matrices, and
// MMD-CD, COV, 1-NNA and JSD (analysis/stats/generation_metrics.h). Chamfer values are squared
// distances in the unit named by `unit` (mm^2 when the unit is known; raw units for the reference protocol).
#pragma once
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis/geometry/mesh.h"

namespace ledvae {

struct GenerationScoreOptions {
  // Points per cloud, drawn with replacement from the vertices; the same indices for the generated and
  // the reference mesh at one position of a batch, new ones for every batch (the authors' sampling).
  // 0: every vertex in order, no randomness (exactly reproducible and checkable).
  int points = 2048;
  int batch = 16;
  std::uint64_t seed = 1;
  // The authors' evaluation code: MMD/COV roles swapped, 1-NNA cross block transposed, JSD of raw
  // coordinates (no normalisation), distances in raw units.
  bool reference_protocol = false;
  double mm_per_unit = 1;  // applied to Chamfer distances unless reference_protocol
  std::string unit = "units";
  int threads = 0;
  bool progress = true;
};

struct GenerationScores {
  long long samples = 0, references = 0;
  int points = 0;  // 0: every vertex
  bool reference_protocol = false;
  std::string chamfer_unit;         // "mm^2" or "units^2"
  double mmd = 0;                   // MMD-CD
  double coverage = 0;              // COV, 0..1
  double one_nna = 0;               // 1-NN accuracy, 0..1 (0.5 ideal)
  double one_nna_delta_percent = 0; // |1-NNA - 0.5| x 100, as the paper's Table 1 reports it
  double jsd = 0;
  double seconds = 0;               // Chamfer matrices and metrics
};

// UsageError for empty sets, meshes of different vertex counts, or (reference protocol) unequal set sizes.
GenerationScores score_generation(const std::vector<Vertices>& samples, const std::vector<Vertices>& references,
                                  const GenerationScoreOptions& options);
nlohmann::json generation_scores_json(const GenerationScores& scores);

// Every mesh of a folder (list_mesh_folder's order), their vertices only.
std::vector<Vertices> read_mesh_folder_vertices(const std::filesystem::path& folder);

}  // namespace ledvae
