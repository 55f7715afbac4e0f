#include "encoder/trainer.h"

#include <cmath>

#include <ATen/CPUGeneratorImpl.h>

#include <chrono>
#include <cstdio>
#include <sstream>

#include "analysis/geometry/graph.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/io/csv.h"
#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/interruption.h"
#include "analysis/shape/model_directory.h"
#include "analysis/core/progress.h"
#include "analysis/core/random.h"
#include "encoder/linear_training.h"
#include "encoder/model_config.h"
#include "encoder/runtime.h"
#include "encoder/torch_io.h"
#include "encoder/training_checkpoint.h"
#include "encoder/training_data.h"
#include "encoder/training_group.h"
#include "encoder/training_step.h"
#include "encoder/validation_codes.h"

namespace ledvae {

namespace fs = std::filesystem;


namespace {

// The state of one training run: the model directory, the network, Adam, the loss terms and the data.
// Data-parallel (o.world.size > 1): every rank holds the whole network and steps it identically; each
// iteration's batch of batch_size meshes is split into world.size equal shards, one per rank (its rows of
// the batch a one-process run draws, with the same noise), and the gradients are averaged before each step,
// so that W ranks step as one process does. Rank 0 alone locks, logs and writes the model directory.
class TrainingRun {
 public:
  TrainingRun(const fs::path& model_dir, const TrainOptions& o)
      : o_(o), group_(checked_world(o)), lock_(group_.rank() == 0 ? std::make_unique<DestinationLock>(model_dir) : nullptr), dir_(model_dir), model_(read_prepared_model(dir_)), config_(resolve_model_config(model_, o)),
        device_(o.device == Device::Cuda ? torch::kCUDA : torch::kCPU), train_(dir_.split("train").cache_rows),
        val_(dir_.split("val").cache_rows), cache_(dir_.coordinates_file()), mean_(vertices_to_tensor(model_.mean)),
        std_(vertices_to_tensor(model_.std)), net_(build_network()),
        optimisers_(make_training_optimisers(net_, is_gan_arch(o.arch), is_wgan_arch(o.arch), o.lr, config_.critic_lr)),
        terms_(model_, device_, config_.paper_losses ? LossForm::Paper : LossForm::Reference) {
    if (first_rank()) {
      // What a killed run (kill -9) left: temporary files, and a checkpoint caught between its renames.
      remove_stale_temporaries(dir_.root());
      recover_interrupted_writes(dir_.checkpoint_folder());
    }
    group_.attach(net_->parameters());
    check_ranks_agree();
  }

  TrainReport run() {
    const auto start = std::chrono::steady_clock::now();
    TrainReport report;
    report.train_meshes = static_cast<int>(train_.size());
    report.val_meshes = static_cast<int>(val_.size());
    report.iterations_per_epoch = iterations_per_epoch();
    std::vector<EpochLog> log;
    if (!o_.resume) initialise_linear_path();
    try {
      report.first_epoch = o_.resume ? resume(log) + 1 : 1;
    } catch (const nlohmann::json::exception& e) {
      throw InputError(ModelDirectory::checkpoint_state(dir_.checkpoint_folder()).string() + ": not a checkpoint state (" +
                       e.what() + ")");
    }
    group_.broadcast_from_first(net_->parameters());  // bit-identical starts, whatever each rank's thread count did
    for (const EpochLog& row : log) early_.update(row.epoch, row.val_total);  // the resumed run's best so far
    report.mean_shape_baseline = mean_shape_baseline();
    last_checkpoint_ = report.first_epoch - 1;  // 0: none yet
    int epoch = report.first_epoch - 1;
    while (epoch < o_.epochs) {
      ++epoch;
      EpochLog row;
      try {
        row = run_epoch(epoch);
      } catch (const Interrupted& stop) {
        throw Interrupted(stop.signal(), interrupted_message(stop.signal(), epoch, log));
      } catch (const PeerLostError& lost) {
        // A scheduler's SIGTERM reaches every rank; one that waited for a peer already gone stops as signalled.
        try {
          throw_if_interrupted();
        } catch (const Interrupted& stop) {
          throw Interrupted(stop.signal(), interrupted_message(stop.signal(), epoch, log));
        }
        throw PeerLostError(std::string(lost.what()) + "; stopped in epoch " + std::to_string(epoch) + ": " + kept_after_stop(log));
      }
      log.push_back(row);
      report.epochs.push_back(row);
      if (first_rank()) write_train_log(dir_.train_log_file(), log);
      if (early_.update(epoch, row.val_total) && keeps_best() && first_rank()) best_ = snapshot_weights(*net_);
      if (first_rank()) print_epoch(epoch, row);
      report.stopped_by = stop_reason(epoch, row, start);
      const bool last = report.stopped_by != StopReason::Epochs || epoch == o_.epochs;
      if (epoch % std::max(1, o_.checkpoint_every) == 0 || last) {
        if (first_rank())
          save_checkpoint(dir_.root(), net_, *optimisers_.main, optimisers_.critic.get(), config_.hyperparameters, epoch, log, best_);
        last_checkpoint_ = epoch;
        completed_ = {};
      } else if (first_rank()) {
        keep_completed_epoch(epoch);
      }
      if (last) break;
    }
    finish(report, log, epoch, start);
    return report;
  }

 private:
  // The state at the end of the last epoch that no checkpoint holds (weights and optimiser moments, in
  // memory: a copy of the network's size), so that a run interrupted in the next epoch can save it.
  struct CompletedEpoch {
    int epoch = 0;
    WeightSnapshot weights;
    std::string optimiser, critic_optimiser;
  };

  static std::string serialised(const torch::optim::Optimizer& optimiser) {
    torch::serialize::OutputArchive archive;
    optimiser.save(archive);
    std::ostringstream bytes;
    archive.save_to(bytes);
    return bytes.str();
  }

  static void load_serialised(torch::optim::Optimizer& optimiser, const std::string& bytes) {
    std::istringstream in(bytes);
    torch::serialize::InputArchive archive;
    archive.load_from(in);
    optimiser.load(archive);
  }

  void keep_completed_epoch(int epoch) {
    completed_.epoch = epoch;
    completed_.weights = snapshot_weights(*net_);
    completed_.optimiser = serialised(*optimisers_.main);
    if (optimisers_.critic) completed_.critic_optimiser = serialised(*optimisers_.critic);
  }

  // Interrupted in `epoch`: the epoch's partial steps are dropped, the last completed epoch is saved as the
  // checkpoint when none holds it yet, and the message says what `--resume` will continue from.
  std::string interrupted_message(int signal, int epoch, const std::vector<EpochLog>& log) {
    return "interrupted by " + signal_name(signal) + " in epoch " + std::to_string(epoch) + "; " + kept_after_stop(log);
  }

  // What a run stopped mid-epoch keeps: rank 0 saves the last completed epoch unless a checkpoint holds it.
  std::string kept_after_stop(const std::vector<EpochLog>& log) {
    if (!first_rank())
      return "rank 0 keeps the checkpoint" + (last_checkpoint_ > 0 ? " (epoch " + std::to_string(last_checkpoint_) + " or later)" : std::string()) +
             ": start every rank again with --resume (any world size whose ranks divide --batch-size)";
    if (completed_.epoch > last_checkpoint_) {
      restore_weights(*net_, completed_.weights);
      load_serialised(*optimisers_.main, completed_.optimiser);
      if (optimisers_.critic) load_serialised(*optimisers_.critic, completed_.critic_optimiser);
      save_checkpoint(dir_.root(), net_, *optimisers_.main, optimisers_.critic.get(), config_.hyperparameters, completed_.epoch, log, best_);
      last_checkpoint_ = completed_.epoch;
    }
    std::string text;
    if (last_checkpoint_ > 0)
      text += "the checkpoint holds epoch " + std::to_string(last_checkpoint_) + ": `ledvae train --model " + dir_.root().string() +
              " --resume` continues from epoch " + std::to_string(last_checkpoint_ + 1) + " (network.pt is untouched)";
    else
      text += "no epoch was complete, so nothing was kept: the next run starts from the beginning (network.pt is untouched)";
    return text;
  }

  void print_epoch(int epoch, const EpochLog& row) const {
    if (is_gan_arch(o_.arch))
      std::fprintf(stderr, "epoch %d/%d: generator %.5f (adversarial %.4g, LE %.4f, Laplacian %.4g), critic %.4g, val critic %.5f, lr %.3g, %.1fs\n",
                   epoch, o_.epochs, row.train_total, row.train_model_term, row.train_le_generator, row.train_laplacian, row.train_critic,
                   row.val_total, row.lr, row.seconds);
    else
      std::fprintf(stderr, "epoch %d/%d: train %.5f (rec %.5f, le %.4f/%.4f%s), val %.5f (vertex error %.3f of the distance to the mean), lr %.3g, %.1fs\n",
                   epoch, o_.epochs, row.train_total, row.train_reconstruction, row.train_le_encoder, row.train_le_generator,
                   model_term_text(row).c_str(), row.val_total, row.val_relative_error, row.lr, row.seconds);
  }

  // The last epoch run: which weights network.pt gets, model.json, and what the user should know.
  void finish(TrainReport& report, const std::vector<EpochLog>& log, int epoch, std::chrono::steady_clock::time_point start) {
    report.last_epoch = epoch;
    // The best epoch's weights are at hand unless a resumed run lost them (a checkpoint without them).
    report.best_epoch = keeps_best() && (!best_.empty() || !first_rank()) ? early_.best_epoch() : epoch;
    for (const EpochLog& row : log)
      if (row.epoch == report.best_epoch) report.best_val_reconstruction = row.val_reconstruction;
    if (!first_rank()) {  // rank 0 writes the model
      report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      return;
    }
    if (report.best_epoch != epoch) restore_weights(*net_, best_);
    if (o_.arch == Arch::LedVae) {
      const ValidationSplit split{model_, cache_, train_, val_, mean_, std_, device_};
      report_code_agreement(net_, terms_, split, report);
      report_code_locality(net_, terms_.kappa(), split, report);
    }
    save_trained_model(report);
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (report.stopped_by != StopReason::Epochs)
      std::fprintf(stderr, "stopped after epoch %d (%s); network.pt holds epoch %d\n", epoch, stop_reason_name(report.stopped_by),
                   report.best_epoch);
    if (!is_gan_arch(o_.arch) && !report.below_baseline())
      std::fprintf(stderr,
                   "warning: the validation reconstruction (%.4g) has not fallen below 90%% of the mean-shape baseline (%.4g): "
                   "the model reconstructs little more than the mean shape. Train longer (--epochs, --max-minutes) or with "
                   "the default preset's learning rate\n",
                   report.best_val_reconstruction, report.mean_shape_baseline);
  }

  void check_options() const {
    if (o_.batch_size < 1) throw UsageError("--batch-size must be at least 1");
    if (o_.epochs < 1) throw UsageError("--epochs must be at least 1");
    if (o_.lr_decay_every < 0 || !(o_.lr_decay_factor > 0 && o_.lr_decay_factor <= 1))
      throw UsageError("--lr-decay: expected EVERY:FACTOR with EVERY >= 1 and 0 < FACTOR <= 1");
    if (o_.warmup_epochs < 0) throw UsageError("--warmup-epochs must be non-negative");
    if (o_.early_stopping_patience < 0) throw UsageError("--early-stopping must be non-negative");
    if (o_.max_minutes && !(*o_.max_minutes > 0)) throw UsageError("--max-minutes must be positive");
    if (!(o_.region_mixing >= 0 && o_.region_mixing <= 1)) throw UsageError("--region-mixing must be in [0, 1]");
    if (iterations_per_epoch() == 0)
      throw InputError(dir_.root().string() + ": " + std::to_string(train_.size()) + " training meshes, fewer than one batch of " +
                       std::to_string(o_.batch_size) + " (lower --batch-size)");
  }
  // What a distributed world needs of the options, checked before this rank waits for the others.
  static const TrainWorld& checked_world(const TrainOptions& o) {
    if (!o.world.distributed()) return o.world;
    if (o.batch_size < 1 || o.batch_size % o.world.size != 0)
      throw UsageError("--batch-size " + std::to_string(o.batch_size) + " is not a multiple of the world size " + std::to_string(o.world.size) +
                       ": each rank takes an equal share of every batch");
    if (o.arch == Arch::DipVaeI || o.arch == Arch::SdVae)
      throw UsageError(std::string("--arch ") + arch_name(o.arch) + " trains on one process only: its " +
                       (o.arch == Arch::DipVaeI ? "covariance of mu over the batch" : "swapped batch's consistency") +
                       " is not a mean over meshes, so shards of the batch do not add up to it");
    return o.world;
  }
  int iterations_per_epoch() const { return static_cast<int>(train_.size()) / o_.batch_size; }
  bool first_rank() const { return group_.rank() == 0; }
  GradientReducer* reducer() { return group_.distributed() ? &group_ : nullptr; }
  int64_t shard_rows() const { return o_.batch_size / group_.size(); }
  // This rank's rows of a whole batch's tensor (rows [rank * B / W, (rank + 1) * B / W)).
  torch::Tensor shard(const torch::Tensor& batch) const {
    return group_.distributed() ? batch.narrow(0, group_.rank() * shard_rows(), shard_rows()) : batch;
  }
  // This rank's meshes of iteration `it` of an epoch's order.
  torch::Tensor shard_batch(const std::vector<long long>& order, int it) const {
    const size_t first = static_cast<size_t>(it) * static_cast<size_t>(o_.batch_size) + static_cast<size_t>(group_.rank() * shard_rows());
    return batch_tensor(cache_, order, first, static_cast<size_t>(shard_rows()), mean_, std_, device_);
  }
  // Per-rank means (of equal shards) into the whole batch's means; per-rank shares into totals.
  void average_over_ranks(const std::vector<double*>& values) { sum_over_ranks(values, 1.0 / group_.size()); }
  void sum_over_ranks(const std::vector<double*>& values, double factor = 1) {
    if (!group_.distributed()) return;
    std::vector<double> v;
    for (double* x : values) v.push_back(*x);
    group_.sum(v);
    for (size_t i = 0; i < values.size(); ++i) *values[i] = v[i] * factor;
  }
  // The validation batches (of batch_size, from `first`) are dealt to the ranks in turn.
  bool my_validation_batch(size_t first) const {
    return static_cast<int>((first / static_cast<size_t>(o_.batch_size)) % static_cast<size_t>(group_.size())) == group_.rank();
  }

  // The ranks must train the same model the same way: rank 0's options and data sizes against this one's.
  void check_ranks_agree() {
    if (!group_.distributed()) return;
    nlohmann::json mine = config_.hyperparameters;
    mine["epochs"] = o_.epochs;
    mine["train_meshes"] = train_.size();
    mine["val_meshes"] = val_.size();
    mine["resume"] = o_.resume;
    const nlohmann::json first = nlohmann::json::parse(group_.text_from_first("options", mine.dump()));
    for (auto it = first.begin(); it != first.end(); ++it)
      if (mine.value(it.key(), nlohmann::json()) != it.value())
        throw UsageError("rank " + std::to_string(group_.rank()) + " of " + std::to_string(group_.size()) + ": " + it.key() + " is " +
                         mine.value(it.key(), nlohmann::json()).dump() + " here and " + it.value().dump() +
                         " on rank 0; every rank must be started with the same options on the same model directory");
  }
  bool keeps_best() const { return o_.early_stopping_patience > 0; }

  // Early stopping, then the time budget: no epoch is started that would end past it (judged by the
  // epoch just run).
  StopReason stop_reason(int epoch, const EpochLog& row, std::chrono::steady_clock::time_point start) {
    if (keeps_best() && early_.should_stop(epoch)) return StopReason::EarlyStopping;
    if (!o_.max_minutes || epoch >= o_.epochs) return StopReason::Epochs;
    // rank 0's clock decides for every rank
    std::vector<double> clock{first_rank() ? std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() + row.seconds : 0.0};
    group_.sum(clock);
    if (clock[0] > *o_.max_minutes * 60) return StopReason::TimeBudget;
    return StopReason::Epochs;
  }

  // The validation reconstruction loss of predicting the mean shape (standardised: zero).
  double mean_shape_baseline() const {
    if (is_gan_arch(o_.arch)) return 0;  // a GAN reconstructs nothing
    torch::NoGradGuard no_grad;
    double baseline = 0;
    const size_t batch = static_cast<size_t>(o_.batch_size);
    for (size_t first = 0; first < val_.size(); first += batch) {
      const size_t count = std::min(val_.size() - first, batch);
      const torch::Tensor x = batch_tensor(cache_, val_, first, count, mean_, std_, device_);
      baseline += terms_.reconstruction(torch::zeros_like(x), x).item<double>() * count / val_.size();
    }
    return baseline;
  }

  LedVaeNetwork build_network() const {
    check_options();
    configure_torch({o_.device, o_.threads});
    torch::manual_seed(o_.seed);  // weight initialisation
    LedVaeNetwork net(model_, config_.shape);
    net->to(device_);
    return net;
  }

  // The linear path of an led-ae generator (whose code is zhat itself) starts at the least-squares read-out
  // of the training meshes from their eigenprojections, so that training starts at the linear ceiling
  // instead of the mean shape; the spiral path's last layer starts at zero and learns the residual. An
  // encoder's codes are far from zhat at first, and a path fitted to zhat turned them into shapes far
  // worse than the mean (LED-VAE: validation error 1.8 of the mean shape's after one epoch): there the
  // path starts at zero and is learned.
  void initialise_linear_path() {
    if (!net_->generator_linear || config_.code_source != CodeSource::Eigenprojection) return;
    torch::NoGradGuard no_grad;
    const int64_t latent = config_.shape.latent;
    const torch::TensorOptions f64 = torch::TensorOptions().dtype(torch::kFloat64).device(device_);
    torch::Tensor zz = torch::zeros({latent, latent}, f64), xz = torch::zeros({net_->generator_linear->weight.size(0), latent}, f64);
    const size_t batch = 64;
    for (size_t first = 0; first < train_.size(); first += batch) {
      const size_t count = std::min(train_.size() - first, batch);
      const torch::Tensor x = batch_tensor(cache_, train_, first, count, mean_, std_, device_);
      const torch::Tensor z = terms_.eigenprojections(x).to(torch::kFloat64);
      zz += z.t().mm(z);
      xz += x.reshape({x.size(0), -1}).to(torch::kFloat64).t().mm(z);
    }
    // A ridge of 1e-6 of the mean eigenvalue of Z'Z keeps the read-out unique where the training meshes are
    // fewer than the latents or a region's codes are collinear (the phantom's 20 meshes, 36 latents).
    zz += torch::eye(latent, f64) * (1e-6 * zz.trace().item<double>() / static_cast<double>(latent) + 1e-12);
    net_->generator_linear->weight.copy_(torch::linalg_solve(zz, xz.t()).t().to(torch::kFloat32));
    net_->output_conv->layer->weight.zero_();
  }

  // Loads the checkpoint into the network and Adam; returns its epoch and fills the log so far.
  int resume(std::vector<EpochLog>& log) {
    const fs::path state_file = ModelDirectory::checkpoint_state(dir_.checkpoint_folder());
    if (!fs::exists(state_file)) throw InputError(dir_.root().string() + ": --resume, but there is no checkpoint/state.json");
    const nlohmann::json state = nlohmann::json::parse(read_file_bytes(state_file));
    const nlohmann::json& saved = state.at("hyperparameters");
    const nlohmann::json& hyper = config_.hyperparameters;
    for (auto it = hyper.begin(); it != hyper.end(); ++it)
      if (it.key() != "epochs" && saved.value(it.key(), nlohmann::json()) != it.value())
        throw InputError(state_file.string() + ": --resume with a changed hyper-parameter: " + it.key() + " was " +
                         saved.value(it.key(), nlohmann::json()).dump() + ", now " + it.value().dump());
    load_weights(*net_, ModelDirectory::checkpoint_weights(dir_.checkpoint_folder()));
    torch::serialize::InputArchive optimiser;
    optimiser.load_from(ModelDirectory::checkpoint_optimiser(dir_.checkpoint_folder()).string());
    optimisers_.main->load(optimiser);
    if (optimisers_.critic) {
      torch::serialize::InputArchive critic;
      critic.load_from(ModelDirectory::checkpoint_critic_optimiser(dir_.checkpoint_folder()).string());
      optimisers_.critic->load(critic);
    }
    log = log_from_json(state.at("log"));
    const fs::path best = ModelDirectory::checkpoint_best_weights(dir_.checkpoint_folder());
    if (keeps_best() && fs::exists(best)) {
      const WeightSnapshot current = snapshot_weights(*net_);
      load_weights(*net_, best);
      best_ = snapshot_weights(*net_);
      restore_weights(*net_, current);
    }
    const int epoch = state.at("epoch").get<int>();
    std::fprintf(stderr, "resuming after epoch %d\n", epoch);
    return epoch;
  }

  EpochLog run_epoch(int epoch) {
    const auto epoch_start = std::chrono::steady_clock::now();
    EpochLog row;
    row.epoch = epoch;
    row.lr = scheduled_learning_rate(o_, epoch, iterations_per_epoch() - 1, iterations_per_epoch());
    train_pass(epoch, row);
    validation_pass(row);
    if (!std::isfinite(row.val_total))
      throw DivergedError(dir_.root().string() + ": the validation loss of epoch " + std::to_string(epoch) +
                          " is not finite although training was; nothing of this epoch was saved" +
                          (last_checkpoint_ > 0 ? " (the checkpoint holds epoch " + std::to_string(last_checkpoint_) + ")" : ""));
    row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_start).count();
    return row;
  }

  std::vector<long long> epoch_order(int epoch) const {
    std::vector<long long> order = train_;
    Rng rng = Rng::stream(o_.seed, static_cast<std::uint64_t>(epoch));
    for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
    return order;
  }

  // The epoch's shuffle and each iteration's noise are functions of (seed, epoch, iteration).
  void train_pass(int epoch, EpochLog& row) {
    if (is_gan_arch(o_.arch)) return gan_train_pass(epoch, row);
    const int iterations = iterations_per_epoch(), batch = o_.batch_size;
    const std::vector<long long> order = epoch_order(epoch);
    net_->train();
    ProgressBar progress("epoch " + std::to_string(epoch) + "/" + std::to_string(o_.epochs), iterations);
    for (int it = 0; it < iterations; ++it) {
      throw_if_interrupted();
      torch::Tensor x;
      if (o_.region_mixing > 0)  // mixed across the whole batch, as one process mixes it, then this rank's share
        x = shard(mix_regions(batch_tensor(cache_, order, static_cast<size_t>(it) * batch, batch, mean_, std_, device_), epoch, it));
      else
        x = shard_batch(order, it);
      std::optional<SwappedRegion> swapped;
      if (o_.arch == Arch::SdVae) std::tie(x, swapped) = swap_batch(x, epoch, it);
      const int64_t noise_rows = group_.distributed() ? batch : x.size(0);
      const torch::Tensor noise = shard(iteration_noise(o_.seed, epoch, it, {noise_rows, config_.shape.latent})).to(device_);
      const double lr = scheduled_learning_rate(o_, epoch, it, iterations);
      for (auto& group : optimisers_.main->param_groups()) group.options().set_lr(lr);
      const StepLosses l = vae_iteration(net_, terms_, x, noise, config_.weights, config_.code_source, swapped ? &*swapped : nullptr,
                                         *optimisers_.main, [&](const StepLosses& losses) {
                                           // stop before a non-finite step reaches the weights
                                           if (!std::isfinite(losses.total.item<double>()) || !std::isfinite(losses.le_generator.item<double>()))
                                             throw DivergedError(divergence_message(dir_.root(), epoch, it + 1, iterations, losses, last_checkpoint_, o_.lr));
                                         }, reducer());
      const double total = l.total.item<double>(), le_generator = l.le_generator.item<double>();
      row.train_total += total;
      row.train_reconstruction += l.reconstruction.item<double>();
      row.train_kl += l.kl.item<double>();
      row.train_laplacian += l.laplacian.item<double>();
      row.train_le_encoder += l.le_encoder.item<double>();
      row.train_le_generator += le_generator;
      row.train_model_term += l.model_term.item<double>();
      progress.advance();
    }
    progress.finish();
    const double n = iterations;
    row.train_total /= n; row.train_reconstruction /= n; row.train_kl /= n;
    row.train_laplacian /= n; row.train_le_encoder /= n; row.train_le_generator /= n; row.train_model_term /= n;
    average_over_ranks({&row.train_total, &row.train_reconstruction, &row.train_kl, &row.train_laplacian, &row.train_le_encoder,
                        &row.train_le_generator, &row.train_model_term});
  }

  // A GAN epoch (training_step.h): per iteration the generator step, then the critic's loss and, every
  // critic_every iterations, its step; WGAN weights clipped before the critic's loss as the reference does.
  void gan_train_pass(int epoch, EpochLog& row) {
    const int iterations = iterations_per_epoch(), batch = o_.batch_size;
    const std::vector<long long> order = epoch_order(epoch);
    const double clip = config_.gan_clip;
    const long long total_iterations = static_cast<long long>(o_.epochs) * iterations;
    net_->train();
    ProgressBar progress("epoch " + std::to_string(epoch) + "/" + std::to_string(o_.epochs), iterations);
    for (int it = 0; it < iterations; ++it) {
      throw_if_interrupted();
      const torch::Tensor real = shard_batch(order, it);
      const torch::Tensor z = shard(iteration_noise(o_.seed, epoch, it, {batch, config_.shape.latent})).to(device_);
      const long long global = static_cast<long long>(epoch - 1) * iterations + it;
      const double sigma = o_.instance_noise > 0 ? std::max(0.0, 1.0 - static_cast<double>(global) / (o_.instance_noise * total_iterations)) : 0.0;
      torch::Tensor fake_noise, real_noise;
      if (sigma > 0) {
        const std::vector<int64_t> whole{batch, real.size(1), real.size(2)};
        fake_noise = sigma * shard(iteration_noise(o_.seed, epoch, it, whole, 0x6e6f697365ULL)).to(device_);
        real_noise = sigma * shard(iteration_noise(o_.seed, epoch, it, whole, 0x7265616cULL)).to(device_);
      }
      const double lr = scheduled_learning_rate(o_, epoch, it, iterations);
      for (auto& group : optimisers_.main->param_groups()) group.options().set_lr(lr);
      GanInputs in{real, z, fake_noise, real_noise, torch::Tensor()};
      if (config_.gan.gradient_penalty > 0) {  // the penalty's interpolation weights, U(0, 1) per mesh
        at::Generator uniform = at::detail::createCPUGenerator(splitmix64(splitmix64(o_.seed ^ 0x6d6978ULL) ^ static_cast<std::uint64_t>(global)));
        in.mix = shard(torch::rand({batch}, uniform)).to(device_);
      }
      const GanLosses l = gan_iteration(net_, terms_, config_.gan, clip, in, it % o_.critic_every == 0, *optimisers_.main,
                                        *optimisers_.critic, [&](const char* which, const torch::Tensor& loss) {
                                          if (!std::isfinite(loss.item<double>())) throw DivergedError(gan_divergence(epoch, it, iterations, which, loss));
                                        }, reducer());
      row.train_total += l.generator_total.item<double>();
      row.train_laplacian += l.laplacian.item<double>();
      row.train_le_generator += l.le.item<double>();
      row.train_model_term += l.adversarial.item<double>();
      row.train_critic += l.critic.item<double>();
      progress.advance();
    }
    progress.finish();
    const double n = iterations;
    row.train_total /= n; row.train_laplacian /= n; row.train_le_generator /= n; row.train_model_term /= n; row.train_critic /= n;
    average_over_ranks({&row.train_total, &row.train_laplacian, &row.train_le_generator, &row.train_model_term, &row.train_critic});
  }

  std::string gan_divergence(int epoch, int iteration, int iterations, const char* which, const torch::Tensor& loss) const {
    char text[256];
    std::snprintf(text, sizeof text, ": training diverged at epoch %d, iteration %d of %d: the %s loss is %g. Nothing of this epoch was saved; ",
                  epoch, iteration + 1, iterations, which, loss.item<double>());
    return dir_.root().string() + text +
           (last_checkpoint_ > 0 ? "the checkpoint holds epoch " + std::to_string(last_checkpoint_) : std::string("no checkpoint was written yet")) +
           "; train again with a smaller --lr or --critic-lr";
  }

  // A GAN's validation loss: its critic's on the validation meshes against as many fakes of fixed codes.
  void gan_validation_pass(EpochLog& row) {
    torch::NoGradGuard no_grad;
    net_->eval();
    GanWeights plain = config_.gan;
    plain.gradient_penalty = 0;
    const size_t batch = static_cast<size_t>(o_.batch_size);
    for (size_t first = 0; first < val_.size(); first += batch) {
      if (!my_validation_batch(first)) continue;
      const size_t count = std::min(val_.size() - first, batch);
      const torch::Tensor real = batch_tensor(cache_, val_, first, count, mean_, std_, device_);
      const torch::Tensor z = iteration_noise(o_.seed, 0, static_cast<long long>(first), {static_cast<int64_t>(count), config_.shape.latent}, 0x76616cULL).to(device_);
      row.val_total += gan_critic_loss(net_, real, net_->generate(z), plain).item<double>() * count / val_.size();
    }
    sum_over_ranks({&row.val_total});
  }

  std::string model_term_text(const EpochLog& row) const {
    char text[96];
    if (o_.arch != Arch::DipVaeI && o_.arch != Arch::SdVae) return "";
    std::snprintf(text, sizeof text, ", %s %.4g", o_.arch == Arch::DipVaeI ? "dip" : "consistency", row.train_model_term);
    return text;
  }

  // SD-VAE: one region per batch (a function of seed, epoch, iteration), swapped between every pair of its meshes.
  std::pair<torch::Tensor, std::optional<SwappedRegion>> swap_batch(const torch::Tensor& x, int epoch, int iteration) {
    Rng rng = Rng::stream(splitmix64(o_.seed ^ 0x7377617000000000ULL) ^ static_cast<std::uint64_t>(epoch),
                          static_cast<std::uint64_t>(iteration));
    if (swap_regions_.empty())
      for (const LocalEigenbasis& b : model_.local_bases)
        swap_regions_.push_back(torch::tensor(std::vector<int64_t>(b.vertices.begin(), b.vertices.end()), torch::kInt64).to(device_));
    const int64_t region = static_cast<int64_t>(rng.below(swap_regions_.size()));
    const SwappedRegion swapped{x.size(0), region * terms_.kappa(), terms_.kappa()};
    return {swap_region_batch(x, swap_regions_[static_cast<size_t>(region)]), swapped};
  }

  // With probability region_mixing (a function of seed, epoch, iteration) every region of the batch is
  // taken from a seeded permutation of the batch's meshes, blended over the region's border fade.
  torch::Tensor mix_regions(const torch::Tensor& x, int epoch, int iteration) {
    Rng rng = Rng::stream(splitmix64(o_.seed ^ 0x6d69780000000000ULL) ^ static_cast<std::uint64_t>(epoch),
                          static_cast<std::uint64_t>(iteration));
    if (!(rng.uniform() < o_.region_mixing)) return x;
    if (mixing_.empty()) prepare_mixing();
    const int64_t b = x.size(0);
    torch::Tensor mixed = x.clone();
    for (const RegionMixing& r : mixing_) {
      std::vector<int64_t> order(static_cast<size_t>(b));
      for (int64_t i = 0; i < b; ++i) order[static_cast<size_t>(i)] = i;
      for (int64_t i = b - 1; i > 0; --i) std::swap(order[static_cast<size_t>(i)], order[rng.below(static_cast<std::uint64_t>(i) + 1)]);
      const torch::Tensor from = x.index_select(1, r.vertices).index_select(0, torch::tensor(order, torch::kInt64).to(device_));
      const torch::Tensor own = mixed.index_select(1, r.vertices);
      mixed.index_copy_(1, r.vertices, own + r.weights * (from - own));
    }
    return mixed;
  }
  void prepare_mixing() {
    const Mesh& t = model_.hierarchy.meshes.at(0);
    const Adjacency adjacency = adjacency_from_edges(unique_edges(t.F), t.vertex_count());
    for (const LocalEigenbasis& b : model_.local_bases) {
      const Eigen::VectorXd w = border_fade(b.vertices, adjacency, 3);
      std::vector<int64_t> v(b.vertices.begin(), b.vertices.end());
      std::vector<float> wf(static_cast<size_t>(w.size()));
      for (Eigen::Index i = 0; i < w.size(); ++i) wf[static_cast<size_t>(i)] = static_cast<float>(w[i]);
      mixing_.push_back({torch::tensor(v, torch::kInt64).to(device_),
                         torch::tensor(wf, torch::kFloat).view({1, -1, 1}).to(device_)});
    }
  }

  // Every validation mesh counts (the last batch may be partial), weighted by batch size.
  void validation_pass(EpochLog& row) {
    if (is_gan_arch(o_.arch)) return gan_validation_pass(row);
    torch::NoGradGuard no_grad;
    double distance = 0;  // mean distance of the validation meshes to the mean shape
    net_->eval();
    const size_t batch = static_cast<size_t>(o_.batch_size);
    for (size_t first = 0; first < val_.size(); first += batch) {
      if (!my_validation_batch(first)) continue;
      const size_t count = std::min(val_.size() - first, batch);
      const torch::Tensor x = batch_tensor(cache_, val_, first, count, mean_, std_, device_);
      const StepLosses l = compute_losses(net_, terms_, x, torch::Tensor(), config_.weights, config_.code_source);
      row.val_total += l.total.item<double>() * count / val_.size();
      row.val_reconstruction += l.reconstruction.item<double>() * count / val_.size();
      const torch::Tensor raw_error = ((l.output - x) * std_.to(device_)).norm(2, {2}).mean(1);  // (B), raw units
      const torch::Tensor raw_distance = (x * std_.to(device_)).norm(2, {2}).mean(1);
      row.val_vertex_error += raw_error.sum().item<double>() / val_.size();
      distance += raw_distance.sum().item<double>() / val_.size();
    }
    sum_over_ranks({&row.val_total, &row.val_reconstruction, &row.val_vertex_error, &distance});
    row.val_relative_error = distance > 0 ? row.val_vertex_error / distance : 0;
  }

  void save_trained_model(const TrainReport& report) {
    net_->to(torch::kCPU);
    save_atomically(*net_, dir_.weights_file());
    nlohmann::json manifest = dir_.read_manifest();
    manifest["training"] = training_block(config_.hyperparameters, report, o_, ModelDirectory::weights_name());
    dir_.write_manifest(manifest);
  }

  const TrainOptions& o_;
  TrainingGroup group_;  // the ranks of a data-parallel run (this process alone by default)
  const std::unique_ptr<DestinationLock> lock_;  // one process trains (or prepares) a model directory at a time; rank 0's
  const ModelDirectory dir_;
  const PreparedModel model_;
  const ModelConfig config_;
  const torch::Device device_;
  const std::vector<long long> train_, val_;
  const CoordinateCache cache_;
  const torch::Tensor mean_, std_;
  LedVaeNetwork net_;
  TrainingOptimisers optimisers_;  // Adam over every parameter; a GAN's G's and its D's or C's
  const LossTerms terms_;
  EarlyStopping early_{o_.early_stopping_patience};
  WeightSnapshot best_;  // the best validation epoch's weights, when early stopping keeps them
  struct RegionMixing {
    torch::Tensor vertices, weights;  // (N_w) int64, (1, N_w, 1) border fade
  };
  std::vector<RegionMixing> mixing_;
  std::vector<torch::Tensor> swap_regions_;  // SD-VAE: each region's vertices (int64)

  int last_checkpoint_ = 0;
  CompletedEpoch completed_;
};

}  // namespace

TrainReport train_model(const fs::path& model_dir, const TrainOptions& o) {
  if (is_linear_arch(o.arch) && o.world.distributed())
    throw UsageError(std::string("--arch ") + arch_name(o.arch) + " is fitted in one pass by one process: leave out --world-size and --distributed");
  if (is_linear_arch(o.arch)) return fit_linear_model(model_dir, o);
  return TrainingRun(model_dir, o).run();
}

}  // namespace ledvae
