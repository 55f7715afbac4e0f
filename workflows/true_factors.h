// Known factors of a population (factors.csv of `ledvae synth`: subject, then one column per factor)
// matched to a model's split, and the mean displacement field of each factor estimated from the split's
// meshes by least squares (X_s - mean = sum_j (f_sj - mean_j) b_j); for evaluate and study traversals.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "analysis/shape/model_directory.h"

namespace ledvae {

struct TrueFactors {
  std::vector<std::string> names;  // factor columns, e.g. nose_1 ... size
  Eigen::MatrixXd values;          // subjects x factors, in the order asked for
};
// InputError naming the file for a subject without a row or a non-numeric cell.
TrueFactors read_true_factors(const std::filesystem::path& csv, const std::vector<std::string>& subjects);

// (3N) x factors, interleaved xyz: the displacement per unit of each factor, fitted on the split's meshes
// from the model's coordinate cache (streamed; needs more subjects than factors).
Eigen::MatrixXd factor_displacement_fields(const ModelDirectory& model_dir, const SplitSubjects& split,
                                           const TrueFactors& factors);

}  // namespace ledvae
