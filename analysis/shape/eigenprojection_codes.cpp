#include "analysis/shape/eigenprojection_codes.h"

#include "analysis/core/parallel.h"

namespace ledvae {

Eigen::MatrixXd eigenprojection_codes(const PreparedModel& model, const std::vector<Vertices>& meshes, int threads) {
  Eigen::Index latent = 0;
  for (const LocalEigenbasis& b : model.local_bases) latent += b.basis.cols();
  Eigen::MatrixXd codes(static_cast<Eigen::Index>(meshes.size()), latent);
  parallel_for(static_cast<long long>(meshes.size()), threads, [&](long long i) {
    const Vertices d = meshes[static_cast<size_t>(i)] - model.mean;
    codes.row(i) = project_all(model.local_bases, displacement_field(d, model.normals, model.signed_distance)).transpose();
  });
  return codes;
}

}  // namespace ledvae
