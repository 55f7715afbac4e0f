// The per-vertex field whose local eigenprojections the LED-VAE learns, from d = X - M (raw units,
// N x 3) and the template normals n (N x 3, unit). One column per channel, N x C:
//   norm   (C = 1): sign(<d_i, n_i>) * |d_i|, sign(0) = 0 — the paper's signed distance (Foti et al. 2023)
//   normal (C = 1): <d_i, n_i>, the normal component alone (linear in d)
//   xyz    (C = 3): d itself; each region's kappa components are chosen across the three coordinates
#pragma once
#include <Eigen/Core>
#include <string>

#include "analysis/geometry/mesh.h"

namespace ledvae {

enum class SignedDistance { Norm, Normal, Xyz };

SignedDistance parse_signed_distance(const std::string& name);  // UsageError naming --signed-distance
const char* signed_distance_name(SignedDistance variant);
int channel_count(SignedDistance variant);

Eigen::MatrixXd displacement_field(const Vertices& displacement, const Vertices& normals, SignedDistance variant);

// The paper's form as one vector (the Norm column of displacement_field).
Eigen::VectorXd signed_distances(const Vertices& displacement, const Vertices& normals);

}  // namespace ledvae
