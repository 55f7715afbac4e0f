// One LED-VAE / VAE iteration (Foti et al. 2023, Eq. 4): losses of a batch and the backward with the routing
// L_LE(X, mu) -> encoder only, L_LE(X', mu.detach()) -> generator only (backward with the generator's
// parameters as inputs, before the total), then one optimiser step over every parameter.
#pragma once
#include <torch/torch.h>

#include "encoder/losses.h"
#include "encoder/network.h"

namespace ledvae {

struct LossWeights {
  double alpha = 50, beta = 1e-4, eta1 = 1, eta2 = 0.5;
  // DIP-VAE-I (losses.h): weight of the regulariser on the covariance of mu, and its lambdas.
  double dip = 0, dip_lambda_od = 10, dip_lambda_d = 100;
  DipCovariance dip_covariance = DipCovariance::Batch;
  // SD-VAE: weight of the latent consistency of a swapped batch, and its margins.
  double consistency = 0, margin_region = 0.5, margin_rest = 0.5;
};

// The region swapped into an SD-VAE batch (x is then swap_region_batch of `originals` meshes).
struct SwappedRegion {
  int64_t originals = 0, first_latent = 0, kappa = 0;
};

struct StepLosses {
  torch::Tensor total;          // L_R + beta L_KL + eta1 L_LE(X, mu) + alpha L_L + the model's own term (the logged total)
  torch::Tensor reconstruction, kl, laplacian, le_encoder, le_generator;  // unweighted
  torch::Tensor model_term;     // unweighted DIP-VAE-I regulariser or SD-VAE consistency (0 for the others)
  torch::Tensor z;              // the code decoded: mu, or mu + noise * sigma
  torch::Tensor output;         // X' (B, N, 3), standardised
};

// Where the code of a mesh comes from: the network's encoder (LED-VAE, VAE), or the standardised local
// eigenprojections zhat(X) themselves (led-ae: mu = zhat, no sampling, no KL; only the generator learns).
enum class CodeSource { Encoder, Eigenprojection };

// noise: the reparameterisation epsilon (B, latent), or undefined for z = mu (evaluation).
StepLosses compute_losses(LedVaeNetwork& net, const LossTerms& terms, const torch::Tensor& x,
                          const torch::Tensor& noise, const LossWeights& w, CodeSource source = CodeSource::Encoder,
                          const SwappedRegion* swapped = nullptr);
void backward_with_routing(LedVaeNetwork& net, const StepLosses& losses, const LossWeights& w);

}  // namespace ledvae
