// Per-vertex signed displacement fields between decoded shapes: d_i = <x'_i - x_i, n_i> with n the
// template vertex normals (positive = outwards), written as a PLY with scalar fields and as a CSV.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "analysis/geometry/mesh.h"
#include "studies/study_data.h"

namespace ledvae {

class TrainedModel;

// For each latent of the model (region order, k = 1..kappa), the column of `table` named
// `<region>_<k>`; InputError naming the first missing one.
std::vector<int> model_latent_columns(const TrainedModel& model, const NumericTable& table);

// The region name of every template vertex ("" for vertices in no region).
std::vector<std::string> vertex_regions(const TrainedModel& model);

Eigen::VectorXd normal_displacement(const Vertices& from, const Vertices& to, const Vertices& normals);

using NamedField = std::pair<std::string, Eigen::VectorXd>;
// <stem>.ply (`shape` with the fields as vertex properties) and <stem>.csv (vertex, region, fields).
void write_displacement_files(const std::filesystem::path& stem, const Mesh& shape, const std::vector<std::string>& regions,
                              const std::vector<NamedField>& fields);

}  // namespace ledvae
