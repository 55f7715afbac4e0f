#include "encoder/training_step.h"

namespace ledvae {

StepLosses compute_losses(LedVaeNetwork& net, const LossTerms& terms, const torch::Tensor& x,
                          const torch::Tensor& noise, const LossWeights& w, CodeSource source, const SwappedRegion* swapped) {
  StepLosses out;
  torch::Tensor mu, logvar;
  if (source == CodeSource::Eigenprojection) {
    torch::NoGradGuard no_grad;
    mu = terms.eigenprojections(x);
  } else {
    std::tie(mu, logvar) = net->encode(x);
  }
  torch::Tensor z = mu;
  if (noise.defined() && logvar.defined()) z = mu + noise * torch::exp(0.5 * logvar);
  const torch::Tensor output = net->generate(z);
  out.output = output;
  out.z = z;
  out.reconstruction = terms.reconstruction(output, x);
  out.laplacian = terms.laplacian(output);
  out.kl = logvar.defined() ? terms.kl(mu, logvar) : torch::zeros({}, x.options());
  out.total = out.reconstruction + w.beta * out.kl + w.alpha * out.laplacian;
  out.model_term = torch::zeros({}, x.options());
  if (w.dip != 0) {
    out.model_term = dip_vae_i_regulariser(mu, w.dip_lambda_od, w.dip_lambda_d, w.dip_covariance);
    out.total = out.total + w.dip * out.model_term;
  }
  if (swapped && w.consistency != 0) {
    out.model_term = swap_consistency(z, swapped->originals, swapped->first_latent, swapped->kappa, w.margin_region, w.margin_rest);
    out.total = out.total + w.consistency * out.model_term;
  }
  if (w.eta1 != 0 || w.eta2 != 0) {
    torch::Tensor target;
    if (source == CodeSource::Eigenprojection) {
      target = mu;
    } else {
      torch::NoGradGuard no_grad;
      target = terms.eigenprojections(x);
    }
    out.le_encoder = terms.local_eigenprojection_to(mu, target);
    out.le_generator = terms.local_eigenprojection(mu.detach(), output);
    out.total = out.total + w.eta1 * out.le_encoder;
  } else {
    out.le_encoder = out.le_generator = torch::zeros({}, x.options());
  }
  return out;
}

void backward_with_routing(LedVaeNetwork& net, const StepLosses& losses, const LossWeights& w) {
  if (w.eta2 != 0) {
    const std::vector<torch::Tensor> generator = net->generator_parameters();
    torch::autograd::backward({w.eta2 * losses.le_generator}, {}, /*retain_graph=*/true, false, generator);
  }
  losses.total.backward();
}

}  // namespace ledvae
