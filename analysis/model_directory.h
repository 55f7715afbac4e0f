// The prepared part of a model directory (DESIGN.md formats): model.json (format version, template
// checksum, parameters, region table with latent slices) and the arrays as .npy — normalisation
// mean.npy/std.npy (N x 3, float64), normals.npy, and per region local_eigenbases/<name>/ with
// vertices.npy (int64), basis.npy (N_w x kappa), mean.npy and scale.npy (kappa), selected.npy; and the
// pooling hierarchy in hierarchy/: level_<l>.ply meshes, down_<l>.npy (kept indices), up_<l>_indices.npy
// (nnz x 2 int64 row, column) with up_<l>_values.npy, spirals_<l>.npy.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/coordinate_cache.h"
#include "analysis/hierarchy.h"
#include "analysis/spirals.h"
#include "analysis/local_eigenprojection.h"
#include "analysis/template.h"

namespace ledvae {

constexpr int kModelFormatVersion = 1;

struct PreparedModel {
  nlohmann::json manifest;                  // model.json
  Vertices mean, std, normals;
  std::vector<std::string> region_names;
  std::vector<LocalEigenbasis> local_bases;
  Hierarchy hierarchy;                      // hierarchy/level_<l>.ply, down_<l>.npy, up_<l>_*.npy
  std::vector<Spirals> spirals;             // hierarchy/spirals_<l>.npy (int64, N_l x L), levels 0..L-1
};

// Writes the arrays and model.json into `folder` (which must exist); each file atomically.
void write_prepared_model(const std::filesystem::path& folder, const PreparedModel& model);
// Reads and checks a model directory; InputError naming the file for anything missing or malformed.
PreparedModel read_prepared_model(const std::filesystem::path& folder);
nlohmann::json read_model_manifest(const std::filesystem::path& folder);
std::string write_json_text(const nlohmann::json& j);  // pretty, stable key order, trailing newline

}  // namespace ledvae
