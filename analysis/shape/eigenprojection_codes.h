// The exact local codes of a prepared model: per mesh X (raw units, template correspondence) the
// standardised local eigenprojections zhat(X) of the model's displacement field of X - M (M x F*kappa,
// regions in latent order). Closed form and local by construction: a vertex outside region w does not
// enter zhat_w.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "analysis/shape/model_directory.h"

namespace ledvae {

Eigen::MatrixXd eigenprojection_codes(const PreparedModel& model, const std::vector<Vertices>& meshes, int threads = 0);

}  // namespace ledvae
