// A PCA shape model folder: mean.ply (carries the faces), components.npy (C x 3N, interleaved xyz)
// and variances.npy (C). Sample: x = mean + sum_c eps_c sqrt(lambda_c) s component_c, eps ~ N(0, 1)
// from stream `subject` of the seed, s = std_scale.
#pragma once
#include <cstdint>
#include <filesystem>

#include "analysis/geometry/mesh.h"

namespace ledvae {

struct PcaModel {
  Mesh mean;
  Eigen::MatrixXd components;  // C x 3N
  Eigen::VectorXd variances;   // C, non-negative
};

PcaModel load_pca_model(const std::filesystem::path& folder);
Vertices sample_pca_model(const PcaModel& model, std::uint64_t seed, std::uint64_t subject, double std_scale);

}  // namespace ledvae
