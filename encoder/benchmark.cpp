#include "encoder/benchmark.h"

#include <chrono>
#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/shape/model_directory.h"
#include "encoder/model_config.h"
#include "encoder/runtime.h"
#include "encoder/training_group.h"
#include "encoder/training_step.h"

namespace ledvae {

namespace {

// The reference preset's settings for `arch` (as the authors' configs, the peer the README compares with).
TrainOptions benchmark_options(Arch arch, int batch) {
  TrainOptions options = preset_train_options(TrainPreset::Reference);
  options.arch = arch;
  options.batch_size = batch;
  options.early_stopping_patience = 0;
  return options;
}

}  // namespace

NetworkTimings benchmark_network(const std::filesystem::path& model_dir, const std::string& arch_text, int batch, int iterations,
                                 int threads, int encode_meshes, const TrainWorld& world) {
  configure_torch({Device::Cpu, threads});
  const Arch arch = parse_arch(arch_text);
  if (is_linear_arch(arch)) throw UsageError("bench: " + arch_text + " is fitted in closed form; it has no training iteration");
  const PreparedModel model = read_prepared_model(model_dir);
  if (world.distributed() && (batch % world.size != 0 || arch == Arch::DipVaeI || arch == Arch::SdVae))
    throw UsageError("bench --world-size " + std::to_string(world.size) + ": needs --batch-size a multiple of it and an architecture "
                     "other than dip-vae-i and sd-vae (train's rule)");
  const TrainOptions options = benchmark_options(arch, batch);
  const ModelConfig config = resolve_model_config(model, options);
  torch::manual_seed(1);
  LedVaeNetwork net(model, config.shape);
  const LossTerms terms(model, torch::kCPU);
  TrainingOptimisers optimisers = make_training_optimisers(net, is_gan_arch(arch), is_wgan_arch(arch), options.lr, config.critic_lr);
  TrainingGroup group(world);
  group.attach(net->parameters());
  GradientReducer* reducer = world.distributed() ? &group : nullptr;
  NetworkTimings t;
  t.world_size = world.size;
  for (const torch::Tensor& p : net->parameters()) t.parameters += p.numel();
  t.arch = arch_name(arch);
  t.batch = batch;
  t.threads = torch::get_num_threads();
  t.vertices = model.hierarchy.meshes[0].vertex_count();
  // SD-VAE draws floor(sqrt(batch)) meshes and swaps them into that many squared (the reference: 4 -> 16).
  const int drawn = arch == Arch::SdVae ? std::max(2, static_cast<int>(std::floor(std::sqrt(batch + 0.5)))) : batch / world.size;
  t.training_meshes_per_iteration = arch == Arch::SdVae ? drawn : batch;
  const torch::Tensor x = torch::randn({drawn, t.vertices, 3});
  std::vector<torch::Tensor> regions;
  for (const LocalEigenbasis& b : model.local_bases) regions.push_back(torch::tensor(std::vector<int64_t>(b.vertices.begin(), b.vertices.end()), torch::kInt64));
  const double clip = config.gan_clip;
  for (int it = 0; it < iterations + 2; ++it) {
    const auto start = std::chrono::steady_clock::now();
    if (is_gan_arch(arch)) {
      const GanInputs in{x, torch::randn({drawn, config.shape.latent}), torch::Tensor(), torch::Tensor(), torch::Tensor()};
      gan_iteration(net, terms, config.gan, clip, in, true, *optimisers.main, *optimisers.critic, [](const char*, const torch::Tensor&) {},
                    reducer);
    } else {
      // SD-VAE's swap is part of its iteration: B meshes become B^2.
      torch::Tensor input = x;
      SwappedRegion swapped;
      if (arch == Arch::SdVae) {
        const size_t region = static_cast<size_t>(it) % regions.size();
        input = swap_region_batch(x, regions[region]);
        swapped = {drawn, static_cast<int64_t>(region) * terms.kappa(), terms.kappa()};
      }
      const torch::Tensor noise = torch::randn({input.size(0), config.shape.latent});
      vae_iteration(net, terms, input, noise, config.weights, config.code_source, arch == Arch::SdVae ? &swapped : nullptr,
                    *optimisers.main, [](const StepLosses&) {}, reducer);
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (it >= 2) t.iteration_seconds.push_back(s);  // two warm-up iterations
  }
  if (world.distributed()) {  // one gradient's bytes alone, blocking: what a step would wait for without the overlap
    torch::Tensor gradient = torch::ones({t.parameters});
    for (int it = 0; it < iterations + 2; ++it) {
      std::vector<double> align{1.0};
      group.sum(align);  // the ranks start the clock together
      const auto start = std::chrono::steady_clock::now();
      group.sum(gradient);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (it >= 2) t.allreduce_seconds.push_back(s);
    }
  }
  if (encode_meshes > 0 && !is_gan_arch(arch)) {
    torch::NoGradGuard no_grad;
    net->eval();
    const int encode_batch = 64;
    const torch::Tensor xs = torch::randn({encode_batch, t.vertices, 3});
    net->encode(xs);  // warm-up
    const auto start = std::chrono::steady_clock::now();
    int done = 0;
    while (done < encode_meshes) {
      net->encode(xs);
      done += encode_batch;
    }
    t.encode_meshes_per_second = done / std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return t;
}

}  // namespace ledvae
