#include "encoder/benchmark.h"

#include <chrono>
#include <cmath>
#include <fstream>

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

// Forward multiply-adds x 2 of a network part at a batch; `reads_data` the share whose input needs no gradient
// (the mesh itself: an encoder's first products; the code: the generator's first, needed by the routing's pass 1).
struct PartProducts {
  double forward = 0, reads_data = 0;
};

double linear_flops(const torch::nn::Linear& l, int64_t rows) { return 2.0 * rows * l->weight.size(0) * l->weight.size(1); }
double conv_flops(const SpiralConv& c, int64_t batch) { return linear_flops(c->layer, batch * c->rows()); }

PartProducts encoder_products(LedVaeNetwork& net, int64_t batch) {
  PartProducts p;
  for (size_t l = 0; l < net->encoder_convs->size(); ++l) {
    const double f = conv_flops(SpiralConv(net->encoder_convs->ptr<SpiralConvImpl>(l)), batch);
    p.forward += f;
    if (l == 0) p.reads_data += f;
  }
  const bool local_heads = net->shape().encoder != EncoderKind::Spiral;
  auto heads = [&](torch::nn::ModuleList& list) {
    if (!list) return;
    for (size_t r = 0; r < list->size(); ++r) {
      const double f = linear_flops(torch::nn::Linear(list->ptr<torch::nn::LinearImpl>(r)), batch);
      p.forward += f;
      if (net->shape().encoder == EncoderKind::Local) p.reads_data += f;  // they read the mesh's coordinates
    }
  };
  if (local_heads) {
    heads(net->local_mu);
    heads(net->local_logvar);
  } else {
    p.forward += linear_flops(net->mu_head, batch);
    if (net->logvar_head) p.forward += linear_flops(net->logvar_head, batch);
  }
  return p;
}

PartProducts generator_products(LedVaeNetwork& net, int64_t batch) {
  PartProducts p;
  p.reads_data = linear_flops(net->generator_input, batch) + (net->generator_linear ? linear_flops(net->generator_linear, batch) : 0.0);
  p.forward = p.reads_data + conv_flops(net->output_conv, batch);
  for (size_t l = 0; l < net->generator_convs->size(); ++l) p.forward += conv_flops(SpiralConv(net->generator_convs->ptr<SpiralConvImpl>(l)), batch);
  return p;
}

// One VAE-family iteration's products (backward_with_routing): the forward, then for every product its weight
// gradient (as many flops as its forward) and its input gradient where a pass needs it. Routed (eta2 and a trained
// encoder): the generator's input gradients twice (pass 1 to the code, pass 2), its weight gradients once.
double vae_iteration_flops(LedVaeNetwork& net, int64_t batch, const ModelConfig& config) {
  const PartProducts g = generator_products(net, batch);
  if (config.code_source == CodeSource::Eigenprojection) return g.forward + g.forward + (g.forward - g.reads_data);
  const PartProducts e = encoder_products(net, batch);
  const double encoder = e.forward + e.forward + (e.forward - e.reads_data);
  if (config.weights.eta2 == 0) return encoder + g.forward + g.forward + g.forward;
  return encoder + g.forward + g.forward /*pass 1*/ + g.forward + (g.forward - g.reads_data) /*pass 2*/;
}

// The process's resident high-water mark in KiB (/proc/self/status VmHWM), and its reset ("5" into clear_refs).
long long resident_high_water_kib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stoll(line.substr(6));
  return 0;
}

bool reset_resident_high_water() {
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
  clear.close();
  return static_cast<bool>(clear);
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
  t.peak_rss_reset = reset_resident_high_water();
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
  t.peak_rss_kib = resident_high_water_kib();
  if (!is_gan_arch(arch)) t.iteration_gflop = vae_iteration_flops(net, arch == Arch::SdVae ? drawn * drawn : drawn, config) / 1e9;
  t.sgemm_gflops = measured_sgemm_gflops();
  t.blas = blas_library();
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
