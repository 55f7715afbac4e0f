#include "encoder/trainer.h"

#include <cmath>

#include <ATen/CPUGeneratorImpl.h>

#include <chrono>
#include <cstdio>

#include "analysis/coordinate_cache.h"
#include "analysis/csv.h"
#include "analysis/errors.h"
#include "analysis/files.h"
#include "analysis/model_directory.h"
#include "analysis/progress.h"
#include "analysis/random.h"
#include "encoder/model_config.h"
#include "encoder/runtime.h"
#include "encoder/torch_io.h"
#include "encoder/training_step.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

std::vector<long long> split_indices(const fs::path& model_dir, const std::string& part) {
  const CsvTable split = read_csv(model_dir / "split.csv");
  const int column = split.column("split");
  std::vector<long long> out;
  for (size_t r = 0; r < split.rows.size(); ++r)
    if (split.rows[r][column] == part) out.push_back(static_cast<long long>(r));
  return out;
}

// A standardised batch (B, N, 3) from the memory-mapped cache.
torch::Tensor batch_tensor(const CoordinateCache& cache, const std::vector<long long>& subjects, size_t first,
                           size_t count, const torch::Tensor& mean, const torch::Tensor& std, const torch::Device& device) {
  const int n = cache.vertex_count();
  torch::Tensor x = torch::empty({static_cast<int64_t>(count), n, 3});
  float* dst = x.data_ptr<float>();
  for (size_t b = 0; b < count; ++b)
    std::memcpy(dst + b * static_cast<size_t>(n) * 3, cache.subject_data(subjects[first + b]), sizeof(float) * n * 3);
  return ((x - mean) / std).to(device);
}

torch::Tensor iteration_noise(std::uint64_t seed, int epoch, long long iteration, int64_t batch, int64_t latent) {
  const std::uint64_t stream = splitmix64(splitmix64(seed) ^ (static_cast<std::uint64_t>(epoch) << 32) ^
                                          static_cast<std::uint64_t>(iteration));
  at::Generator generator = at::detail::createCPUGenerator(stream);
  return torch::randn({batch, latent}, generator, torch::TensorOptions().dtype(torch::kFloat));
}

void write_log(const fs::path& file, const std::vector<EpochLog>& rows) {
  write_file_atomically(file, [&](std::ostream& out) {
    out << "epoch,train_total,train_reconstruction,train_kl,train_laplacian,train_le_encoder,train_le_generator,"
           "val_total,val_reconstruction,seconds,lr\n";
    out.precision(9);
    for (const EpochLog& e : rows)
      out << e.epoch << ',' << e.train_total << ',' << e.train_reconstruction << ',' << e.train_kl << ','
          << e.train_laplacian << ',' << e.train_le_encoder << ',' << e.train_le_generator << ',' << e.val_total << ','
          << e.val_reconstruction << ',' << e.seconds << ',' << e.lr << '\n';
  });
}

nlohmann::json log_json(const std::vector<EpochLog>& rows) {
  nlohmann::json j = nlohmann::json::array();
  for (const EpochLog& e : rows)
    j.push_back({e.epoch, e.train_total, e.train_reconstruction, e.train_kl, e.train_laplacian, e.train_le_encoder,
                 e.train_le_generator, e.val_total, e.val_reconstruction, e.seconds, e.lr});
  return j;
}

std::vector<EpochLog> log_from_json(const nlohmann::json& j) {
  std::vector<EpochLog> rows;
  for (const auto& r : j) {
    EpochLog e;
    e.epoch = r[0];
    e.train_total = r[1]; e.train_reconstruction = r[2]; e.train_kl = r[3]; e.train_laplacian = r[4];
    e.train_le_encoder = r[5]; e.train_le_generator = r[6]; e.val_total = r[7]; e.val_reconstruction = r[8];
    e.seconds = r[9];
    e.lr = r.size() > 10 ? r[10].get<double>() : 0.0;  // checkpoints before the lr column
    rows.push_back(e);
  }
  return rows;
}

void save_checkpoint(const fs::path& model_dir, LedVaeNetwork& net, torch::optim::Adam& adam,
                     const nlohmann::json& hyper, int epoch, const std::vector<EpochLog>& log) {
  StagedDirectory staged(model_dir / "checkpoint", true);
  save_atomically(*net, staged.path() / "network.pt");
  save_atomically(adam, staged.path() / "optimizer.pt");
  nlohmann::json state = {{"epoch", epoch}, {"hyperparameters", hyper}, {"log", log_json(log)},
                          {"note", "the random state is a function of (seed, epoch, iteration): nothing else to save"}};
  write_file_atomically(staged.path() / "state.json", [&](std::ostream& o) { o << write_json_text(state); });
  staged.commit();
}

std::string divergence_message(const fs::path& model_dir, int epoch, int iteration, int iterations, const StepLosses& l,
                               int last_checkpoint, double lr) {
  char text[512];
  std::snprintf(text, sizeof text,
                "training diverged at epoch %d, iteration %d of %d: loss %g (reconstruction %g, KL %g, Laplacian %g, "
                "LE encoder %g, LE generator %g). Nothing of this epoch was saved; ",
                epoch, iteration, iterations, l.total.item<double>(), l.reconstruction.item<double>(), l.kl.item<double>(),
                l.laplacian.item<double>(), l.le_encoder.item<double>(), l.le_generator.item<double>());
  std::string m = model_dir.string() + ": " + text;
  if (last_checkpoint > 0) {
    m += "the checkpoint holds epoch " + std::to_string(last_checkpoint) + "";
  } else {
    m += "no checkpoint was written yet";
  }
  char advice[96];
  std::snprintf(advice, sizeof advice, "; train again with a smaller --lr (this run: %g)", lr);
  return m + advice;
}

}  // namespace

TrainReport train_model(const fs::path& model_dir, const TrainOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const PreparedModel model = read_prepared_model(model_dir);
  const ModelConfig config = resolve_model_config(model, o);
  configure_torch({o.device, o.threads});
  const torch::Device device(o.device == "cuda" ? torch::kCUDA : torch::kCPU);
  torch::manual_seed(o.seed);  // weight initialisation

  TrainReport report;
  const std::vector<long long> train = split_indices(model_dir, "train"), val = split_indices(model_dir, "val");
  report.train_meshes = static_cast<int>(train.size());
  report.val_meshes = static_cast<int>(val.size());
  const int batch = o.batch_size;
  if (batch < 1) throw UsageError("--batch-size must be at least 1");
  if (o.epochs < 1) throw UsageError("--epochs must be at least 1");
  report.iterations_per_epoch = static_cast<int>(train.size()) / batch;
  if (report.iterations_per_epoch == 0)
    throw InputError(model_dir.string() + ": " + std::to_string(train.size()) + " training meshes, fewer than one batch of " +
                     std::to_string(batch) + " (lower --batch-size)");

  const CoordinateCache cache(model_dir / "coordinates.npy");
  const torch::Tensor mean = vertices_to_tensor(model.mean), stddev = vertices_to_tensor(model.std);
  LedVaeNetwork net(model, config.shape);
  net->to(device);
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(o.lr));
  const LossTerms terms(model, device, config.paper_losses ? LossForm::Paper : LossForm::Reference);
  const nlohmann::json hyper = config.hyperparameters;

  int first_epoch = 1;
  std::vector<EpochLog> log;
  if (o.resume) {
    const fs::path state_file = model_dir / "checkpoint" / "state.json";
    if (!fs::exists(state_file)) throw InputError(model_dir.string() + ": --resume, but there is no checkpoint/state.json");
    const nlohmann::json state = nlohmann::json::parse(read_file_bytes(state_file));
    const nlohmann::json& saved = state.at("hyperparameters");
    for (auto it = hyper.begin(); it != hyper.end(); ++it)
      if (it.key() != "epochs" && saved.value(it.key(), nlohmann::json()) != it.value())
        throw InputError(state_file.string() + ": --resume with a changed hyper-parameter: " + it.key() + " was " +
                         saved.value(it.key(), nlohmann::json()).dump() + ", now " + it.value().dump());
    load_weights(*net, model_dir / "checkpoint" / "network.pt");
    torch::serialize::InputArchive optimiser;
    optimiser.load_from((model_dir / "checkpoint" / "optimizer.pt").string());
    adam.load(optimiser);
    first_epoch = state.at("epoch").get<int>() + 1;
    log = log_from_json(state.at("log"));
    std::fprintf(stderr, "resuming after epoch %d\n", first_epoch - 1);
  }
  report.first_epoch = first_epoch;
  const LossWeights w = config.weights;
  const int64_t latent = config.shape.latent;

  if (o.lr_decay_every < 0 || !(o.lr_decay_factor > 0 && o.lr_decay_factor <= 1))
    throw UsageError("--lr-decay: expected EVERY:FACTOR with EVERY >= 1 and 0 < FACTOR <= 1");
  int last_checkpoint = first_epoch - 1;  // 0: none yet
  for (int epoch = first_epoch; epoch <= o.epochs; ++epoch) {
    const auto epoch_start = std::chrono::steady_clock::now();
    const double lr = o.lr_decay_every > 0 ? o.lr * std::pow(o.lr_decay_factor, (epoch - 1) / o.lr_decay_every) : o.lr;
    for (auto& group : adam.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    std::vector<long long> order = train;
    Rng rng = Rng::stream(o.seed, static_cast<std::uint64_t>(epoch));
    for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
    net->train();
    EpochLog row;
    row.epoch = epoch;
    row.lr = lr;
    Progress progress("epoch " + std::to_string(epoch) + "/" + std::to_string(o.epochs), report.iterations_per_epoch);
    for (int it = 0; it < report.iterations_per_epoch; ++it) {
      const torch::Tensor x = batch_tensor(cache, order, static_cast<size_t>(it) * batch, batch, mean, stddev, device);
      const torch::Tensor noise = iteration_noise(o.seed, epoch, it, batch, latent).to(device);
      const StepLosses l = compute_losses(net, terms, x, noise, w);
      const double total = l.total.item<double>(), le_generator = l.le_generator.item<double>();
      if (!std::isfinite(total) || !std::isfinite(le_generator))  // stop before a non-finite step reaches the weights
        throw DivergedError(divergence_message(model_dir, epoch, it + 1, report.iterations_per_epoch, l, last_checkpoint, o.lr));
      adam.zero_grad();
      backward_with_routing(net, l, w);
      adam.step();
      row.train_total += total;
      row.train_reconstruction += l.reconstruction.item<double>();
      row.train_kl += l.kl.item<double>();
      row.train_laplacian += l.laplacian.item<double>();
      row.train_le_encoder += l.le_encoder.item<double>();
      row.train_le_generator += le_generator;
      progress.advance();
    }
    progress.finish();
    const double iterations = report.iterations_per_epoch;
    row.train_total /= iterations; row.train_reconstruction /= iterations; row.train_kl /= iterations;
    row.train_laplacian /= iterations; row.train_le_encoder /= iterations; row.train_le_generator /= iterations;
    {
      torch::NoGradGuard no_grad;
      net->eval();
      // Every validation mesh counts (the last batch may be partial), weighted by batch size.
      for (size_t first = 0; first < val.size(); first += static_cast<size_t>(batch)) {
        const size_t count = std::min(val.size() - first, static_cast<size_t>(batch));
        const torch::Tensor x = batch_tensor(cache, val, first, count, mean, stddev, device);
        const StepLosses l = compute_losses(net, terms, x, torch::Tensor(), w);
        row.val_total += l.total.item<double>() * count / val.size();
        row.val_reconstruction += l.reconstruction.item<double>() * count / val.size();
      }
    }
    if (!std::isfinite(row.val_total))
      throw DivergedError(model_dir.string() + ": the validation loss of epoch " + std::to_string(epoch) +
                          " is not finite although training was; nothing of this epoch was saved" +
                          (last_checkpoint > 0 ? " (the checkpoint holds epoch " + std::to_string(last_checkpoint) + ")" : ""));
    row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_start).count();
    log.push_back(row);
    report.epochs.push_back(row);
    write_log(model_dir / "train_log.csv", log);
    std::fprintf(stderr, "epoch %d/%d: train %.5f (rec %.5f, le %.4f/%.4f), val %.5f, %.1fs\n", epoch, o.epochs,
                 row.train_total, row.train_reconstruction, row.train_le_encoder, row.train_le_generator, row.val_total,
                 row.seconds);
    if (epoch % std::max(1, o.checkpoint_every) == 0 || epoch == o.epochs) {
      save_checkpoint(model_dir, net, adam, hyper, epoch, log);
      last_checkpoint = epoch;
    }
  }
  net->to(torch::kCPU);
  save_atomically(*net, model_dir / "network.pt");
  nlohmann::json manifest = read_model_manifest(model_dir);
  manifest["training"] = hyper;
  manifest["training"]["epochs_completed"] = o.epochs;
  manifest["training"]["weights"] = "network.pt";
  manifest["training"]["log"] = "train_log.csv";
  manifest["training"]["command"] = o.command_line;
  write_file_atomically(model_dir / "model.json", [&](std::ostream& f) { f << write_json_text(manifest); });
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace ledvae
