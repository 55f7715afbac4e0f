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
  out.through_output = out.reconstruction + w.alpha * out.laplacian;
  out.on_code = w.beta * out.kl;
  out.model_term = torch::zeros({}, x.options());
  if (w.dip != 0) {
    out.model_term = dip_vae_i_regulariser(mu, w.dip_lambda_od, w.dip_lambda_d, w.dip_covariance);
    out.on_code = out.on_code + w.dip * out.model_term;
  }
  if (swapped && w.consistency != 0) {
    out.model_term = swap_consistency(z, swapped->originals, swapped->first_latent, swapped->kappa, w.margin_region, w.margin_rest);
    out.on_code = out.on_code + w.consistency * out.model_term;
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
    out.on_code = out.on_code + w.eta1 * out.le_encoder;
  } else {
    out.le_encoder = out.le_generator = torch::zeros({}, x.options());
  }
  out.total = out.through_output + out.on_code;
  return out;
}

void backward_with_routing(LedVaeNetwork& net, const StepLosses& losses, const LossWeights& w, GradientReducer* reducer) {
  // Routing is needed when the generator's LE term could reach a trained encoder (not led-ae's eigenprojections).
  if (w.eta2 == 0 || !losses.z.requires_grad()) {
    if (reducer) reducer->begin(net->parameters());
    (w.eta2 != 0 ? losses.total + w.eta2 * losses.le_generator : losses.total).backward();
    if (reducer) reducer->finish();
    return;
  }
  const torch::Tensor code_gradient = torch::autograd::grad({losses.through_output}, {losses.z}, {}, /*retain_graph=*/true)[0];
  if (reducer) reducer->begin(net->parameters());
  // Pass (2) leaves the encoder's part of the graph (z and what it came from) to pass (3): no generator node leads there.
  torch::autograd::backward({losses.through_output + w.eta2 * losses.le_generator}, {}, /*retain_graph=*/false, false,
                            net->generator_parameters());
  std::vector<torch::Tensor> roots{losses.z}, seeds{code_gradient};
  if (losses.on_code.requires_grad()) {
    roots.push_back(losses.on_code);
    seeds.push_back(torch::ones_like(losses.on_code));
  }
  torch::autograd::backward(roots, seeds, false, false, net->encoder_parameters());
  if (reducer) reducer->finish();
}

GanLosses gan_generator_losses(LedVaeNetwork& net, const LossTerms& terms, const torch::Tensor& z, const torch::Tensor& fake_noise,
                               const GanWeights& w) {
  GanLosses l;
  l.fake = net->generate(z);
  l.laplacian = terms.laplacian(l.fake);
  l.le = w.eta != 0 ? terms.local_eigenprojection(z, l.fake) : torch::zeros({}, z.options());
  const torch::Tensor seen = fake_noise.defined() ? l.fake + fake_noise : l.fake;
  const torch::Tensor d = net->discriminate(seen);
  l.adversarial = w.loss == GanLoss::LeastSquares ? 0.5 * (d - 1).pow(2).mean() : -d.mean();
  l.generator_total = l.adversarial + w.eta * l.le + w.alpha * l.laplacian;
  return l;
}

void gan_generator_backward(LedVaeNetwork& net, const GanLosses& losses, GradientReducer* reducer) {
  const std::vector<torch::Tensor> generator = net->generator_parameters();
  if (reducer) reducer->begin(generator);
  torch::autograd::backward({losses.generator_total}, {}, false, false, generator);
  if (reducer) reducer->finish();
}

torch::Tensor gan_critic_loss(LedVaeNetwork& net, const torch::Tensor& real, const torch::Tensor& fake, const GanWeights& w,
                              const torch::Tensor& mix) {
  const torch::Tensor d_real = net->discriminate(real), d_fake = net->discriminate(fake);
  if (w.loss == GanLoss::LeastSquares) return 0.5 * ((d_real - 1).pow(2).mean() + d_fake.pow(2).mean());
  torch::Tensor loss = -d_real.mean() + d_fake.mean();
  if (w.gradient_penalty > 0) {
    const torch::Tensor e = mix.view({-1, 1, 1});
    const torch::Tensor between = (e * real + (1 - e) * fake).detach().requires_grad_(true);
    const torch::Tensor score = net->discriminate(between).sum();
    const torch::Tensor gradient = torch::autograd::grad({score}, {between}, {}, true, true)[0];
    const torch::Tensor norm = gradient.reshape({gradient.size(0), -1}).norm(2, 1);
    loss = loss + w.gradient_penalty * (norm - 1).pow(2).mean();
  }
  return loss;
}

void gan_critic_backward(LedVaeNetwork& net, const torch::Tensor& critic_loss, GradientReducer* reducer) {
  const std::vector<torch::Tensor> critic = net->discriminator_parameters();
  if (reducer) reducer->begin(critic);
  torch::autograd::backward({critic_loss}, {}, false, false, critic);
  if (reducer) reducer->finish();
}

void clip_critic(LedVaeNetwork& net, double c) {
  torch::NoGradGuard no_grad;
  for (torch::Tensor& p : net->discriminator_parameters()) p.clamp_(-c, c);
}

StepLosses vae_iteration(LedVaeNetwork& net, const LossTerms& terms, const torch::Tensor& x, const torch::Tensor& noise,
                         const LossWeights& w, CodeSource source, const SwappedRegion* swapped, torch::optim::Optimizer& optimiser,
                         const std::function<void(const StepLosses&)>& check, GradientReducer* reducer) {
  StepLosses l = compute_losses(net, terms, x, noise, w, source, swapped);
  check(l);
  optimiser.zero_grad();
  backward_with_routing(net, l, w, reducer);
  optimiser.step();
  return l;
}

GanLosses gan_iteration(LedVaeNetwork& net, const LossTerms& terms, const GanWeights& w, double clip, const GanInputs& in,
                        bool step_critic, torch::optim::Optimizer& generator, torch::optim::Optimizer& critic, const LossCheck& check,
                        GradientReducer* reducer) {
  GanLosses l = gan_generator_losses(net, terms, in.z, in.fake_noise, w);
  check("generator", l.generator_total);
  generator.zero_grad();
  gan_generator_backward(net, l, reducer);
  generator.step();
  if (clip > 0) clip_critic(net, clip);  // before the critic's loss, as the reference does
  const torch::Tensor fake = l.fake.detach();
  l.critic = gan_critic_loss(net, in.real_noise.defined() ? in.real + in.real_noise : in.real,
                             in.fake_noise.defined() ? fake + in.fake_noise : fake, w, in.mix);
  check("critic", l.critic);
  if (step_critic) {
    critic.zero_grad();
    gan_critic_backward(net, l.critic, reducer);
    critic.step();
  }
  return l;
}

TrainingOptimisers make_training_optimisers(LedVaeNetwork& net, bool gan, bool wgan, double lr, double critic_lr) {
  TrainingOptimisers o;
  if (!gan) {
    o.main = std::make_unique<torch::optim::Adam>(net->parameters(), torch::optim::AdamOptions(lr));
    return o;
  }
  if (wgan) {
    o.main = std::make_unique<torch::optim::RMSprop>(net->generator_parameters(), torch::optim::RMSpropOptions(lr));
    o.critic = std::make_unique<torch::optim::RMSprop>(net->discriminator_parameters(), torch::optim::RMSpropOptions(critic_lr));
  } else {
    o.main = std::make_unique<torch::optim::Adam>(net->generator_parameters(), torch::optim::AdamOptions(lr));
    o.critic = std::make_unique<torch::optim::SGD>(net->discriminator_parameters(), torch::optim::SGDOptions(critic_lr));
  }
  return o;
}

}  // namespace ledvae
