#include "encoder/benchmark.h"

#include <chrono>

#include "analysis/shape/model_directory.h"
#include "encoder/model_config.h"
#include "encoder/runtime.h"
#include "encoder/training_step.h"

namespace ledvae {

NetworkTimings benchmark_network(const std::filesystem::path& model_dir, int batch, int iterations, int threads,
                                 int encode_meshes) {
  configure_torch({Device::Cpu, threads});
  const PreparedModel model = read_prepared_model(model_dir);
  TrainOptions options = preset_train_options(TrainPreset::Reference);  // the authors' weights, as the peer runs
  options.batch_size = batch;
  const ModelConfig config = resolve_model_config(model, options);
  torch::manual_seed(1);
  LedVaeNetwork net(model, config.shape);
  const LossTerms terms(model, torch::kCPU);
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-4));
  NetworkTimings t;
  t.batch = batch;
  t.threads = torch::get_num_threads();
  t.vertices = model.hierarchy.meshes[0].vertex_count();
  const torch::Tensor x = torch::randn({batch, t.vertices, 3});
  for (int it = 0; it < iterations + 2; ++it) {
    const torch::Tensor noise = torch::randn({batch, config.shape.latent});
    const auto start = std::chrono::steady_clock::now();
    const StepLosses l = compute_losses(net, terms, x, noise, config.weights);
    adam.zero_grad();
    backward_with_routing(net, l, config.weights);
    adam.step();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (it >= 2) t.iteration_seconds.push_back(s);  // two warm-up iterations
  }
  if (encode_meshes > 0) {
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
