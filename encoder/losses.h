// Training losses with the reductions of the authors' reference code (Foti et al. 2023), on standardised
// (B, N, 3) tensors; the paper's forms behind LossForm::Paper.
//   reconstruction: mean over B*N*3 of squared error          (paper: (1/N) ||X'-X||_F^2 per sample)
//   laplacian:      mean over B and N of ||(T X')_i||_2         (paper: (1/N) ||T X'||_F^2)
//   kl:             mean_b -1/2 sum_j (1 + logvar - mu^2 - e^logvar)  (paper: no 1/2)
//   local eigenprojection: mean_b sum_w (1/kappa) sum_k |z_w - zhat_w(X)|  (paper: 1/(F kappa))
#pragma once
#include <torch/torch.h>

#include "analysis/shape/model_directory.h"

namespace ledvae {

enum class LossForm { Reference, Paper };

// The template-derived constants of the losses, on one device.
class LossTerms {
 public:
  LossTerms(const PreparedModel& model, const torch::Device& device, LossForm form = LossForm::Reference);
  torch::Tensor reconstruction(const torch::Tensor& output, const torch::Tensor& target) const;
  torch::Tensor laplacian(const torch::Tensor& output) const;
  torch::Tensor kl(const torch::Tensor& mu, const torch::Tensor& logvar) const;
  // Standardised local eigenprojections zhat(X) of standardised meshes X: (B, F*kappa), of the model's
  // displacement field (signed_distance.h).
  torch::Tensor eigenprojections(const torch::Tensor& x) const;
  torch::Tensor local_eigenprojection(const torch::Tensor& z, const torch::Tensor& x) const;
  // The same against precomputed targets zhat.
  torch::Tensor local_eigenprojection_to(const torch::Tensor& z, const torch::Tensor& target) const;
  int regions() const { return regions_; }
  int kappa() const { return kappa_; }

 private:
  LossForm form_;
  torch::Tensor tutte_;        // sparse N x N
  torch::Tensor sigma_;        // (N, 3) training std
  torch::Tensor normals_;      // (N, 3)
  SignedDistance variant_ = SignedDistance::Norm;
  torch::Tensor projection_;   // (N*C, F*kappa): U*_w placed on each region's rows (channel c_j) and columns
  torch::Tensor mean_, scale_; // (F*kappa)
  int regions_ = 0, kappa_ = 0;
};

}  // namespace ledvae
