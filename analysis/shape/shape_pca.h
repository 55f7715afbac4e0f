// Linear shape models, the classical baselines: one PCA of the training shapes (a point distribution
// model, Cootes et al. 1995), or one PCA per region (the PCA bundle of Foti et al. 2023, Supp. A).
// A code z (L) gives the flattened shape x = mean + B z, B (3N x L, xyz interleaved) with column
// k = sqrt(lambda_k) v_k; the v_k are orthonormal (a bundle's regions have disjoint supports), so the
// training codes have unit variance and z ~ N(0, I) samples the model. An empty column (fewer training
// shapes than components) is zero with variance 0, and its code is always 0.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <vector>

#include "analysis/geometry/mesh.h"

namespace ledvae {

struct LinearShapeModel {
  Eigen::RowVectorXd mean;          // 3N: the training mean, flattened
  Eigen::MatrixXd basis;            // 3N x L
  Eigen::VectorXd variances;        // L: lambda_k, unbiased training variance along v_k
  std::vector<int> column_regions;  // L: the region of each column, -1 for a global component
  int latent_size() const { return static_cast<int>(basis.cols()); }
  int vertex_count() const { return static_cast<int>(mean.size() / 3); }
};

// shapes: training shapes, one flattened row each (n x 3N). InputError for fewer than two rows or
// components < 1.
LinearShapeModel fit_global_pca(const Eigen::MatrixXd& shapes, int components);
// regions: vertex indices per region; each gets components_per_region columns (region r: columns
// r * c .. r * c + c - 1); vertices of no region stay at the mean.
LinearShapeModel fit_pca_bundle(const Eigen::MatrixXd& shapes, const std::vector<std::vector<int>>& regions,
                                int components_per_region);

// Codes of flattened shapes (n x 3N -> n x L): z_k = b_k' (x - mean) / |b_k|^2.
Eigen::MatrixXd linear_codes(const LinearShapeModel& model, const Eigen::MatrixXd& shapes);
// Flattened shapes of codes (n x L -> n x 3N).
Eigen::MatrixXd linear_shapes(const LinearShapeModel& model, const Eigen::MatrixXd& codes);

// Direct manipulation on a linear model, solved exactly: the code nearest `start` (least norm change)
// among those minimising sum over `vertices` of |x(z)_v - target_v|^2, moving only `latents`.
Eigen::RowVectorXd fit_linear_vertices(const LinearShapeModel& model, const Eigen::RowVectorXd& start,
                                       const std::vector<int>& vertices, const Vertices& targets,
                                       const std::vector<int>& latents);

Eigen::RowVectorXd flatten_vertices(const Vertices& v);
Vertices unflatten_vertices(const Eigen::RowVectorXd& row);

// The model's files in `folder` (ModelDirectory's linear_model names), each atomically; reading checks
// the shapes against each other and InputError names the file.
void write_linear_shape_model(const std::filesystem::path& folder, const LinearShapeModel& model);
LinearShapeModel read_linear_shape_model(const std::filesystem::path& folder);

}  // namespace ledvae
