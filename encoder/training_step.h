// One LED-VAE / VAE iteration (Foti et al. 2023, Eq. 4): losses of a batch and the backward with the routing
// L_LE(X, mu) -> encoder only, L_LE(X', mu.detach()) -> generator only, then one optimiser step over every
// parameter. The routed backward passes through the generator once for its weights (backward_with_routing).
#pragma once
#include <torch/torch.h>

#include <functional>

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
  // total = through_output + on_code: L_R + alpha L_L reach the code only through X' = G(z); the rest is a
  // function of mu, logvar and z themselves.
  torch::Tensor through_output, on_code;
  torch::Tensor reconstruction, kl, laplacian, le_encoder, le_generator;  // unweighted
  torch::Tensor model_term;     // unweighted DIP-VAE-I regulariser or SD-VAE consistency (0 for the others)
  torch::Tensor z;              // the code decoded: mu, or mu + noise * sigma
  torch::Tensor output;         // X' (B, N, 3), standardised
};

// Where the code of a mesh comes from: the network's encoder (LED-VAE, VAE), or the standardised local
// eigenprojections zhat(X) themselves (led-ae: mu = zhat, no sampling, no KL; only the generator learns).
enum class CodeSource { Encoder, Eigenprojection };

// Data-parallel training's gradient averaging (training_group.h) around the backward pass that leaves a step's
// gradients final: begin() before it with the parameters the optimiser steps, finish() after it, when .grad holds
// the mean over the ranks. Null: one process.
class GradientReducer {
 public:
  virtual ~GradientReducer() = default;
  virtual void begin(const std::vector<torch::Tensor>& parameters) = 0;
  virtual void finish() = 0;
};

// noise: the reparameterisation epsilon (B, latent), or undefined for z = mu (evaluation).
StepLosses compute_losses(LedVaeNetwork& net, const LossTerms& terms, const torch::Tensor& x,
                          const torch::Tensor& noise, const LossWeights& w, CodeSource source = CodeSource::Encoder,
                          const SwappedRegion* swapped = nullptr);
// The gradients of total + eta2 L_LE(X', mu.detach()) with the second term's reaching the generator only, in three
// passes of which one has the generator's weight gradients: (1) d through_output / dz, through the generator
// without its weight gradients; (2) through_output + eta2 L_LE(X', .) into the generator's parameters; (3) that
// dz and on_code into the encoder's. Each parameter's gradient is then the same sum as backpropagating the total
// and adding the generator LE term's separate backward (the paper's routing), one generator weight pass cheaper.
// Without the term (eta2 = 0) or an encoder to train (led-ae) one backward of the sum does it.
void backward_with_routing(LedVaeNetwork& net, const StepLosses& losses, const LossWeights& w, GradientReducer* reducer = nullptr);

// GANs (Foti et al. 2023 Sec. 3.6; the reference AllGansManager): G is the network's generator, D or the
// critic C its encoder (network.h). One iteration: z ~ N(0, I), X_fake = G(z); the Laplacian and the LE
// term L_LE(z, X_fake) on the clean X_fake, the adversarial term on X_fake plus instance noise; the
// generator's total reaches G's parameters only; then the critic's loss on X_real and X_fake.detach()
// (both with instance noise) reaches D's parameters only.
//   LSGAN: L_G = 1/2 mean((D(X_fake) - 1)^2), L_D = 1/2 [mean((D(X_real) - 1)^2) + mean(D(X_fake)^2)]
//   WGAN:  L_G = -mean(C(X_fake)),            L_C = -mean(C(X_real)) + mean(C(X_fake))
//          [+ gp * mean((|grad C(X_hat)| - 1)^2), X_hat = e X_real + (1 - e) X_fake, e ~ U(0, 1) per mesh]
enum class GanLoss { LeastSquares, Wasserstein };

struct GanWeights {
  GanLoss loss = GanLoss::LeastSquares;
  double alpha = 10;            // Laplacian
  double eta = 0;               // LE on the generator (LED-GANs: 0.5 LSGAN, 0.25 WGAN)
  double gradient_penalty = 0;  // WGAN-GP weight (0: none)
};

struct GanLosses {
  torch::Tensor generator_total;   // L_G + eta L_LE + alpha L_L
  torch::Tensor adversarial, laplacian, le;  // unweighted
  torch::Tensor fake;              // X_fake (B, N, 3), clean
  torch::Tensor critic;            // L_D or L_C (+ the penalty), once computed
};

// fake_noise and real_noise: instance noise already scaled (B, N, 3), or undefined for none.
GanLosses gan_generator_losses(LedVaeNetwork& net, const LossTerms& terms, const torch::Tensor& z, const torch::Tensor& fake_noise,
                               const GanWeights& w);
void gan_generator_backward(LedVaeNetwork& net, const GanLosses& losses, GradientReducer* reducer = nullptr);  // into G's parameters only
// mix: the interpolation weights of the penalty (B), used when w.gradient_penalty > 0.
torch::Tensor gan_critic_loss(LedVaeNetwork& net, const torch::Tensor& real, const torch::Tensor& fake, const GanWeights& w,
                              const torch::Tensor& mix = torch::Tensor());
void gan_critic_backward(LedVaeNetwork& net, const torch::Tensor& critic_loss, GradientReducer* reducer = nullptr);  // into D's only
// WGAN weight clipping: every critic parameter clamped to [-c, c].
void clip_critic(LedVaeNetwork& net, double c);

// One training iteration as the trainer runs it (and `ledvae bench` times it). The checks see the losses
// before they reach the weights (the trainer stops there on a non-finite one).
// VAE family: losses, the routed backward, one step of `optimiser` (over every parameter).
StepLosses vae_iteration(LedVaeNetwork& net, const LossTerms& terms, const torch::Tensor& x, const torch::Tensor& noise,
                         const LossWeights& w, CodeSource source, const SwappedRegion* swapped, torch::optim::Optimizer& optimiser,
                         const std::function<void(const StepLosses&)>& check, GradientReducer* reducer = nullptr);
using LossCheck = std::function<void(const char* which, const torch::Tensor& loss)>;

struct GanInputs {
  torch::Tensor real, z;                 // (B, N, 3) standardised; (B, latent)
  torch::Tensor fake_noise, real_noise;  // instance noise, or undefined
  torch::Tensor mix;                     // gradient-penalty weights (B), or undefined
};
// GAN: the generator step, WGAN clipping (clip > 0), the critic's loss and, when step_critic, its step.
GanLosses gan_iteration(LedVaeNetwork& net, const LossTerms& terms, const GanWeights& w, double clip, const GanInputs& in,
                        bool step_critic, torch::optim::Optimizer& generator, torch::optim::Optimizer& critic, const LossCheck& check,
                        GradientReducer* reducer = nullptr);
// The optimisers of an architecture: the generator's (every parameter's for a VAE; Adam, RMSprop for a
// WGAN) and the critic's (SGD for an LSGAN's D, RMSprop for a WGAN's C; null for a VAE).
struct TrainingOptimisers {
  std::unique_ptr<torch::optim::Optimizer> main, critic;
};
TrainingOptimisers make_training_optimisers(LedVaeNetwork& net, bool gan, bool wgan, double lr, double critic_lr);

}  // namespace ledvae
