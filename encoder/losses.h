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

// DIP-VAE-I (Kumar et al. 2018): lambda_od sum_{i != j} C_ij^2 + lambda_d sum_i (C_ii - 1)^2 of the
// covariance C of mu (B x L). Batch: the standard definition, C = (1/B) sum_b (mu_b - mean_b mu)(...)'.
// Reference: the authors' code, mu centred over its latents (each row minus its own mean) and C =
// centred' centred without the 1/B.
enum class DipCovariance { Batch, Reference };
torch::Tensor dip_vae_i_regulariser(const torch::Tensor& mu, double lambda_od, double lambda_d, DipCovariance form);

// SD-VAE's swap (the authors' SwapFeatures): B meshes (B, N, 3) -> B^2, mesh i * B + j = mesh i with the
// vertices `region` (int64) taken from mesh j; the originals are at (B + 1) i.
torch::Tensor swap_region_batch(const torch::Tensor& x, const torch::Tensor& region);
// Its latent consistency on the codes z (B^2, L) of a swapped batch, the region's latents [first,
// first + kappa): for every pair a < b and every c, with squared distances,
//   lg = |zf[b,c] - zf[a,c]|^2 (same swapped-in source: close), dg = |zf[c,b] - zf[c,a]|^2 (far),
//   dr = |zr[b,c] - zr[a,c]|^2 (the rest, different bases: far), lr = |zr[c,b] - zr[c,a]|^2 (close);
//   L = [sum max(0, lg - dg + margin_region) + sum max(0, lr - dr + margin_rest)] / (B^3 - B^2).
torch::Tensor swap_consistency(const torch::Tensor& z, int64_t batch, int64_t first, int64_t kappa, double margin_region,
                               double margin_rest);

}  // namespace ledvae
