#include "encoder/variation_predictability.h"

#include <chrono>

#include "analysis/core/errors.h"
#include "analysis/core/progress.h"
#include "analysis/core/random.h"
#include "encoder/model_config.h"
#include "encoder/network.h"
#include "encoder/torch_io.h"
#include "encoder/trained_model.h"

namespace ledvae {

VpOptions VpOptions::code_protocol() {
  VpOptions o;
  o.epochs = 100;
  o.train_share = 0.01;
  o.best_of_evaluated_epochs = true;
  return o;
}

namespace {

void check_options(const VpOptions& o, int latents) {
  if (latents < 2) throw UsageError("VP needs at least two latents");
  if (o.pairs < 2 || o.epochs < 1 || o.batch < 1 || o.splits < 1 || !(o.learning_rate > 0))
    throw UsageError("VP: pairs >= 2, epochs, batch and splits >= 1 and a positive learning rate");
  if (!(o.train_share > 0 && o.train_share < 1)) throw UsageError("VP: the train share must lie in (0, 1)");
  const int train = static_cast<int>(o.train_share * o.pairs);
  if (train < o.batch) throw UsageError("VP: " + std::to_string(train) + " training pairs make no batch of " + std::to_string(o.batch));
  if (o.pairs - train < 1) throw UsageError("VP: no pairs left to test on");
}

struct VpData {
  torch::Tensor inputs;  // pairs x N x 3, standardised differences
  torch::Tensor labels;  // pairs, int64
};

VpData make_pairs(const PreparedModel& model, int latents, const CodeGenerator& generate, const VpOptions& o) {
  const auto n = static_cast<int64_t>(model.mean.rows());
  VpData d;
  d.inputs = torch::empty({o.pairs, n, 3});
  d.labels = torch::empty({o.pairs}, torch::kLong);
  const torch::Tensor inverse_std = 1.0 / vertices_to_tensor(model.std).clamp_min(1e-12);
  constexpr int kChunk = 250;
  ProgressBar bar("vp pairs", o.progress ? o.pairs : 0);
  for (int first = 0, chunk = 0; first < o.pairs; first += kChunk, ++chunk) {
    const int count = std::min(kChunk, o.pairs - first);
    Rng rng = Rng::stream(o.seed, 7000 + static_cast<std::uint64_t>(chunk));
    Eigen::MatrixXd z(2 * count, latents);
    for (int p = 0; p < count; ++p) {
      for (int j = 0; j < latents; ++j) z(2 * p, j) = rng.normal();
      z.row(2 * p + 1) = z.row(2 * p);
      const auto k = static_cast<int>(rng.below(static_cast<std::uint64_t>(latents)));
      z(2 * p + 1, k) = rng.normal();
      d.labels[first + p] = k;
    }
    const std::vector<Vertices> meshes = generate(z);
    if (meshes.size() != static_cast<size_t>(2 * count)) throw UsageError("VP: the generator returned the wrong number of meshes");
    for (int p = 0; p < count; ++p) {
      const Vertices diff = meshes[static_cast<size_t>(2 * p)] - meshes[static_cast<size_t>(2 * p + 1)];
      if (diff.rows() != n) throw UsageError("VP: generated meshes have " + std::to_string(diff.rows()) + " vertices, the model " + std::to_string(n));
      d.inputs[first + p] = vertices_to_tensor(diff) * inverse_std;
    }
    bar.advance(count);
  }
  bar.finish();
  return d;
}

double test_accuracy(LedVaeNetwork& net, const VpData& d, const torch::Tensor& test, int batch, const torch::Device& device) {
  torch::NoGradGuard no_grad;
  net->eval();
  int64_t correct = 0;
  for (int64_t first = 0; first < test.size(0); first += batch) {
    const torch::Tensor index = test.slice(0, first, std::min<int64_t>(test.size(0), first + batch));
    const torch::Tensor logits = net->encode(d.inputs.index_select(0, index).to(device)).first;
    correct += logits.argmax(1).to(torch::kCPU).eq(d.labels.index_select(0, index)).sum().item<int64_t>();
  }
  net->train();
  return static_cast<double>(correct) / static_cast<double>(test.size(0));
}

// The epochs the authors' code evaluates: (e + 1) mod (epochs / 10) != 0 (every epoch below 10 epochs).
bool evaluated_by_the_code(int epoch, int epochs) {
  const int period = epochs / 10;
  return period == 0 || (epoch + 1) % period != 0;
}

}  // namespace

VpResult variation_predictability(const PreparedModel& model, const std::vector<int>& channels, int latents,
                                  const CodeGenerator& generate, const VpOptions& o) {
  check_options(o, latents);
  const auto start = std::chrono::steady_clock::now();
  configure_torch({o.device, o.threads});
  const torch::Device device(o.device == Device::Cuda ? torch::kCUDA : torch::kCPU);
  const VpData data = make_pairs(model, latents, generate, o);
  const int train_pairs = static_cast<int>(o.train_share * o.pairs);
  VpResult r;
  r.latents = latents;
  r.chance = 1.0 / latents;
  r.train_pairs = train_pairs;
  r.test_pairs = o.pairs - train_pairs;
  NetworkShape shape;
  shape.channels = channels;
  shape.latent = latents;
  shape.variational = false;
  ProgressBar bar("vp training", o.progress ? static_cast<long long>(o.splits) * o.epochs : 0);
  for (int split = 0; split < o.splits; ++split) {
    torch::manual_seed(o.seed * 1000 + static_cast<std::uint64_t>(split));
    const torch::Tensor order = torch::randperm(o.pairs, torch::kLong);
    const torch::Tensor train = order.slice(0, 0, train_pairs), test = order.slice(0, train_pairs);
    LedVaeNetwork net(model, shape);
    net->to(device);
    net->train();
    torch::optim::Adam adam(net->encoder_parameters(), torch::optim::AdamOptions(o.learning_rate));
    double best = 0, last = 0;
    for (int epoch = 0; epoch < o.epochs; ++epoch) {
      const torch::Tensor shuffled = train.index_select(0, torch::randperm(train_pairs, torch::kLong));
      for (int64_t first = 0; first + o.batch <= train_pairs; first += o.batch) {
        const torch::Tensor index = shuffled.slice(0, first, first + o.batch);
        adam.zero_grad();
        const torch::Tensor logits = net->encode(data.inputs.index_select(0, index).to(device)).first;
        torch::nn::functional::cross_entropy(logits, data.labels.index_select(0, index).to(device)).backward();
        adam.step();
      }
      if (o.best_of_evaluated_epochs && evaluated_by_the_code(epoch, o.epochs)) best = std::max(best, test_accuracy(net, data, test, 256, device));
      bar.advance();
    }
    last = o.best_of_evaluated_epochs ? best : test_accuracy(net, data, test, 256, device);
    r.split_accuracy.push_back(last);
  }
  bar.finish();
  for (double a : r.split_accuracy) r.accuracy += a;
  r.accuracy /= static_cast<double>(r.split_accuracy.size());
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

VpResult variation_predictability(const std::filesystem::path& model_dir, const VpOptions& o) {
  const ModelDirectory dir(model_dir);
  const PreparedModel prepared = read_prepared_model(dir);
  const ModelConfig config = model_config_from_manifest(prepared, model_dir);
  const auto trained = TrainedModel::load(model_dir, o.device, o.threads);
  return variation_predictability(prepared, config.shape.channels, trained->latent_size(),
                                  [&](const Eigen::MatrixXd& z) { return trained->generate(z); }, o);
}

}  // namespace ledvae
