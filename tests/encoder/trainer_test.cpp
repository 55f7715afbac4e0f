// Training through the product: led-ae and the LED-VAE, the code agreement, resume (also after kill -9),
// the schedule, divergence, the time budget, early stopping, one training per model directory.
#include <gtest/gtest.h>
#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include <Eigen/Geometry>
#include <cmath>
#include <csignal>
#include <fstream>
#include <spawn.h>
#include <sys/wait.h>
#include <thread>

#include "analysis/geometry/alignment.h"
#include "analysis/io/codes.h"
#include "analysis/io/csv.h"
#include "analysis/core/files.h"
#include "analysis/io/mesh_io.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/eigenprojection_codes.h"
#include "analysis/shape/model_directory.h"
#include "encoder/model_config.h"
#include "encoder/network.h"
#include "encoder/tiny_model.h"
#include "phantom_model.h"
#include "encoder/trained_model.h"
#include "encoder/training_step.h"
#include "analysis/core/parallel.h"
#include "encoder/torch_io.h"
#include "encoder/trainer.h"
#include "test_support.h"
#include "workflows/evaluate.h"
#include "workflows/populations.h"
#include "workflows/prepare.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::run_ledvae;
using testing::TinyModel;

// --arch led-ae: the code is the eigenprojection (no encoder gradient: the encoder keeps its initial
// weights exactly), the generator learns; the trained model encodes into zhat exactly, without sigma.
TEST_F(TinyModel, LedAeTrainsOnlyTheGeneratorAndEncodesIntoTheEigenprojections) {
  const fs::path ae = fresh_copy("led_ae");
  TrainOptions t;
  t.arch = Arch::LedAe;
  t.epochs = 2;
  t.checkpoint_every = 1;
  const TrainReport report = train_model(ae, t);
  EXPECT_TRUE(report.val_code_agreement.empty());
  const PreparedModel prepared = read_prepared_model(ae);
  const ModelConfig config = model_config_from_manifest(prepared, ae);
  EXPECT_EQ(config.code_source, CodeSource::Eigenprojection);
  EXPECT_EQ(config.weights.eta1, 0.0);
  EXPECT_EQ(config.weights.beta, 0.0);
  torch::manual_seed(t.seed);
  LedVaeNetwork initial(prepared, config.shape), trained(prepared, config.shape);
  load_weights(*trained, ae / "network.pt");
  const auto a = initial->encoder_parameters(), b = trained->encoder_parameters();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(torch::equal(a[i], b[i])) << "encoder parameter " << i;
  const auto ga = initial->generator_parameters(), gb = trained->generator_parameters();
  bool generator_moved = false;
  for (size_t i = 0; i < ga.size(); ++i) generator_moved |= !torch::equal(ga[i], gb[i]);
  EXPECT_TRUE(generator_moved);
  const auto loaded = TrainedModel::load(ae);
  EXPECT_EQ(loaded->arch(), "led-ae");
  EXPECT_FALSE(loaded->has_sigma());
  const std::vector<Vertices> meshes = {read_mesh(mesh(0)).V, read_mesh(mesh(7)).V};
  EXPECT_EQ(loaded->encode(meshes), eigenprojection_codes(prepared, meshes));
  Eigen::MatrixXd sigma;
  EXPECT_THROW(loaded->encode(meshes, &sigma), UsageError);
  EXPECT_THROW(parse_arch("led-ea"), UsageError);
  TrainOptions with_eta1 = t;
  with_eta1.eta1 = 1.0;
  EXPECT_THROW(resolve_model_config(prepared, with_eta1), UsageError);
}

// The default model: led-ae with a linear-spiral generator, whose linear path starts at the least-squares
// read-out of the training meshes from their eigenprojections and whose spiral path starts at zero. With
// a vanishing learning rate, its generator is that read-out (ridge 1e-6 of the mean eigenvalue of Z'Z,
// trainer.cpp), computed here independently in double.
TEST_F(TinyModel, DefaultLedAeStartsAtTheLeastSquaresReadOutOfTheEigenprojections) {
  const fs::path ae = fresh_copy("led_ae_readout");
  TrainOptions t;  // the defaults, but for the step
  ASSERT_EQ(t.arch, Arch::LedAe);
  ASSERT_TRUE(t.linear_generator);
  t.epochs = 1;
  t.lr = 1e-12;
  t.warmup_epochs = 0;
  train_model(ae, t);
  const PreparedModel prepared = read_prepared_model(ae);
  const ModelDirectory dir(ae);
  const CoordinateCache cache(dir.coordinates_file());
  const auto meshes_of = [&](const SplitSubjects& split) {
    std::vector<Vertices> out;
    for (long long row : split.cache_rows) out.push_back(cache.subject(row));
    return out;
  };
  const std::vector<Vertices> train = meshes_of(dir.split("train")), val = meshes_of(dir.split("val"));
  const Eigen::MatrixXd z_train = eigenprojection_codes(prepared, train), z_val = eigenprojection_codes(prepared, val);
  const Eigen::Index n = static_cast<Eigen::Index>(prepared.mean.rows());
  Eigen::MatrixXd x_train(static_cast<Eigen::Index>(train.size()), 3 * n);
  for (size_t i = 0; i < train.size(); ++i)
    for (Eigen::Index v = 0; v < n; ++v)
      for (int c = 0; c < 3; ++c)
        x_train(static_cast<Eigen::Index>(i), 3 * v + c) = (train[i](v, c) - prepared.mean(v, c)) / prepared.std(v, c);
  Eigen::MatrixXd zz = z_train.transpose() * z_train;
  zz.diagonal().array() += 1e-6 * zz.trace() / static_cast<double>(zz.rows()) + 1e-12;
  const Eigen::MatrixXd readout = zz.ldlt().solve(z_train.transpose() * x_train);  // latent x 3N
  const std::vector<Vertices> generated = TrainedModel::load(ae)->generate(z_val);
  double worst = 0, scale = 0;
  for (size_t i = 0; i < val.size(); ++i) {
    const Eigen::RowVectorXd predicted = z_val.row(static_cast<Eigen::Index>(i)) * readout;
    for (Eigen::Index v = 0; v < n; ++v)
      for (int c = 0; c < 3; ++c) {
        const double expected = prepared.mean(v, c) + prepared.std(v, c) * predicted(3 * v + c);
        worst = std::max(worst, std::abs(generated[i](v, c) - expected));
        scale = std::max(scale, std::abs(expected - prepared.mean(v, c)));
      }
  }
  EXPECT_LT(worst, 1e-3 * scale) << "largest difference " << worst << " of displacements up to " << scale;
}

// train measures mu's locality on the validation split: the default (local) encoder's is 0 (up to the
// rounding of other batch sizes) and says nothing; the spiral encoder's leaks, and train warns and records it.
TEST_F(TinyModel, TrainingMeasuresTheLocalityOfMuAndWarnsAboveFivePercent) {
  const nlohmann::json manifest = ModelDirectory(model()).read_manifest();
  ASSERT_TRUE(manifest.at("training").contains("val_mu_locality")) << manifest.dump(2);
  EXPECT_LT(manifest["training"]["val_mu_locality"].at("off_diagonal_share").get<double>(), 1e-4);
  const fs::path spiral = fresh_copy("spiral_locality");
  const auto r = run_ledvae("train --model " + spiral.string() + " --arch led-vae --encoder spiral --epochs 1 --batch-size 4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("locality of mu on the validation split"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("warning: mu is not local"), std::string::npos) << r.output;
  const nlohmann::json trained = ModelDirectory(spiral).read_manifest().at("training");
  EXPECT_EQ(trained.at("encoder"), "spiral");
  const nlohmann::json& locality = trained.at("val_mu_locality");
  EXPECT_GT(locality.at("off_diagonal_share").get<double>(), TrainReport::kLeakyLocality);
  EXPECT_GT(locality.at("largest_leak").get<double>(), 0.0);
  EXPECT_FALSE(locality.at("largest_leak_from").get<std::string>().empty());
}

// A trained LED-VAE reports how its mu follows zhat on the validation split, in the report and model.json.
TEST_F(TinyModel, TrainingRecordsTheCodeAgreementOnTheValidationSplit) {
  const nlohmann::json manifest = ModelDirectory(model()).read_manifest();
  ASSERT_TRUE(manifest.at("training").contains("val_code_agreement")) << manifest.dump(2);
  const nlohmann::json& agreement = manifest["training"]["val_code_agreement"];
  EXPECT_EQ(agreement.size(), read_prepared_model(model()).region_names.size());
  for (const auto& [region, values] : agreement.items()) {
    const double c = values.at("correlation").get<double>();
    EXPECT_TRUE(c >= -1 && c <= 1) << region << " " << c;
    EXPECT_GE(values.at("mean_abs_difference").get<double>(), 0.0);
  }
}

TEST_F(TinyModel, ResumeContinuesToTheSameStateAndRefusesChangedHyperparameters) {
  const fs::path straight = fresh_copy("straight"), resumed = fresh_copy("resumed");
  ASSERT_EQ(run_ledvae("train --model " + straight.string() + " --epochs 3 --batch-size 4 --checkpoint-every 1").exit_code, 0);
  ASSERT_EQ(run_ledvae("train --model " + resumed.string() + " --epochs 1 --batch-size 4 --checkpoint-every 1").exit_code, 0);
  const auto refused = run_ledvae("train --model " + resumed.string() + " --epochs 3 --batch-size 4 --lr 0.01 --resume");
  EXPECT_EQ(refused.exit_code, 3);
  EXPECT_NE(refused.output.find("changed hyper-parameter: lr was 0.001, now 0.01"), std::string::npos) << refused.output;
  // Hyper-parameters not given (here --batch-size) are the checkpoint's, not the defaults.
  const auto r = run_ledvae("train --model " + resumed.string() + " --epochs 3 --checkpoint-every 1 --resume");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto a = TrainedModel::load(straight), b = TrainedModel::load(resumed);
  const std::vector<Vertices> meshes = {read_mesh(mesh(5)).V, read_mesh(mesh(6)).V};
  // Same seed, same thread count: the same arithmetic in the same order.
  EXPECT_LT((a->encode(meshes) - b->encode(meshes)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(read_file_bytes(straight / "train_log.csv").size() > 0, true);
}

TEST_F(TinyModel, StepDecayOfTheLearningRateIsLoggedAndResumed) {
  const fs::path m = fresh_copy("decay");
  ASSERT_EQ(run_ledvae("train --model " + m.string() + " --epochs 2 --batch-size 4 --lr 0.001 --lr-decay 1:0.5 --checkpoint-every 1").exit_code, 0);
  const auto r = run_ledvae("train --model " + m.string() + " --epochs 3 --resume");  // the decay comes from the checkpoint
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const CsvTable log = read_csv(m / "train_log.csv");
  ASSERT_EQ(log.rows.size(), 3u);
  EXPECT_DOUBLE_EQ(log.number(0, log.column("lr")), 0.001);
  EXPECT_DOUBLE_EQ(log.number(1, log.column("lr")), 0.0005);
  EXPECT_DOUBLE_EQ(log.number(2, log.column("lr")), 0.00025);
  EXPECT_EQ(run_ledvae("train --model " + m.string() + " --epochs 4 --lr-decay 2:0.5 --resume").exit_code, 3);
}

// An absurd learning rate makes the loss non-finite within a few iterations: the run stops with exit 4 and
// a message naming the epoch and iteration, and neither the weights nor the log take the diverged state.
TEST_F(TinyModel, DivergenceStopsTrainingWithoutSavingTheDivergedState) {
  const fs::path m = fresh_copy("diverge");
  const std::string weights_before = read_file_bytes(m / "network.pt");
  const auto r = run_ledvae("train --model " + m.string() + " --epochs 3 --batch-size 4 --lr 1e9 --checkpoint-every 1");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("training diverged at epoch 1, iteration"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("smaller --lr"), std::string::npos) << r.output;
  EXPECT_EQ(read_file_bytes(m / "network.pt"), weights_before);
  EXPECT_FALSE(fs::exists(m / "checkpoint"));
}

// A budget shorter than one epoch: the first epoch completes, none is started after it, and the
// checkpoint and model.json say so. A learning rate too small to move the weights leaves the
// reconstruction at the mean shape's, and training says so.
TEST_F(TinyModel, TimeBudgetStopsCleanlyAndAStuckModelIsReported) {
  const fs::path m = fresh_copy("budget");
  const auto r = run_ledvae("train --model " + m.string() + " --arch led-vae --epochs 50 --max-minutes 0.0001 --lr 1e-12 --warmup-epochs 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("stopped after epoch 1 (max-minutes)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("warning: the validation reconstruction"), std::string::npos) << r.output;
  const nlohmann::json training = ModelDirectory(m).read_manifest().at("training");
  EXPECT_EQ(training.at("epochs_completed"), 1);
  EXPECT_EQ(training.at("stopped_by"), "max-minutes");
  EXPECT_EQ(nlohmann::json::parse(read_file_bytes(m / "checkpoint" / "state.json")).at("epoch"), 1);
  const CsvTable log = read_csv(m / "train_log.csv");
  ASSERT_EQ(log.rows.size(), 1u);
  EXPECT_GT(log.number(0, log.column("val_relative_error")), 0.9);
  // Trained for real, the same model is below the baseline: no warning.
  const auto trained = run_ledvae("train --model " + fresh_copy("budget_ok").string() + " --epochs 6");
  ASSERT_EQ(trained.exit_code, 0) << trained.output;
  EXPECT_EQ(trained.output.find("warning: the validation reconstruction"), std::string::npos) << trained.output;
}

// With early stopping network.pt holds the best validation epoch's weights, and a resumed run keeps them.
TEST_F(TinyModel, EarlyStoppingKeepsTheBestEpochsWeights) {
  const fs::path m = fresh_copy("early");
  // An lr that overshoots after a few epochs makes the validation loss rise: early stopping ends it.
  const auto r = run_ledvae("train --model " + m.string() + " --epochs 30 --early-stopping 1 --lr 0.01 --lr-decay 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json training = ModelDirectory(m).read_manifest().at("training");
  const CsvTable log = read_csv(m / "train_log.csv");
  int best = 0;
  double best_loss = 1e300;
  for (size_t i = 0; i < log.rows.size(); ++i)
    if (log.number(i, log.column("val_total")) < best_loss * (1 - 1e-3)) {
      best_loss = log.number(i, log.column("val_total"));
      best = static_cast<int>(log.number(i, log.column("epoch")));
    }
  EXPECT_EQ(training.at("weights_epoch"), best);
  if (training.at("stopped_by") == "early-stopping") {
    EXPECT_LT(best, training.at("epochs_completed").get<int>());
    EXPECT_TRUE(fs::exists(m / "checkpoint" / "best_network.pt"));
  }
  // The saved weights reproduce the best epoch's validation vertex error (evaluate recomputes it).
  EvaluateOptions e;
  e.model_dir = m;
  e.split = "val";
  const EvaluateResult val = run_evaluate(e);
  const double logged = log.number(static_cast<size_t>(best - 1), log.column("val_vertex_error"));
  EXPECT_NEAR(val.reconstruction_error, logged, 1e-4 * logged);
  EXPECT_NEAR(val.relative_error, log.number(static_cast<size_t>(best - 1), log.column("val_relative_error")), 1e-4);
}

// Two processes training (or preparing) one model directory: the second is refused, never interleaved.
TEST_F(TinyModel, ASecondTrainingOfTheSameModelIsRefused) {
  const fs::path busy = fresh_copy("busy");
  const DestinationLock first(busy);
  const auto r = run_ledvae("train --model " + busy.string() + " --epochs 1 --batch-size 4");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find(busy.string() + ": another ledvae process (pid"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(busy / "checkpoint"));
}

TEST_F(TinyModel, ResumeAfterKillNineReachesTheUninterruptedState) {
  const fs::path straight = fresh_copy("k_straight"), killed = fresh_copy("k_killed");
  const std::string common = " --epochs 4 --batch-size 4 --checkpoint-every 1 --threads 2";
  ASSERT_EQ(run_ledvae("train --model " + straight.string() + common).exit_code, 0);
  // Start the same run, kill -9 it once its first checkpoint exists, then resume.
  ASSERT_TRUE(testing::kill_ledvae_when({"train", "--model", killed.string(), "--epochs", "4", "--batch-size", "4", "--checkpoint-every", "1",
                                         "--threads", "2"},
                                        [&] { return fs::exists(killed / "checkpoint" / "state.json"); }, 30));
  const auto r = run_ledvae("train --model " + killed.string() + common + " --resume");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Nothing the killed run was writing is left behind: no temporary files, no staged checkpoint, no lock.
  for (const fs::path& folder : {killed, killed.parent_path()})
    for (const auto& entry : fs::directory_iterator(folder)) {
      const std::string name = entry.path().filename().string();
      EXPECT_TRUE(name.find(".tmp-") == std::string::npos && name.find(".partial-") == std::string::npos &&
                  name.find(".lock") == std::string::npos)
          << entry.path();
    }
  const auto a = TrainedModel::load(straight), b = TrainedModel::load(killed);
  const std::vector<Vertices> meshes = {read_mesh(mesh(7)).V, read_mesh(mesh(8)).V};
  EXPECT_LT((a->encode(meshes) - b->encode(meshes)).cwiseAbs().maxCoeff(), 1e-6);
}

TEST_F(TinyModel, SigtermSavesTheLastCompletedEpochAndResumeReachesTheUninterruptedState) {
  // Checkpoints only at the end (--checkpoint-every 100): the interrupted run has none on disk when the
  // signal comes, so what --resume finds is the epoch the trainer kept in memory and saved on the way out.
  const fs::path interrupted = fresh_copy("t_interrupted"), straight = fresh_copy("t_straight");
  fs::remove(interrupted / "train_log.csv");  // the copy's own training's log: count this run's epochs only
  const std::string network_before = read_file_bytes(interrupted / "network.pt");
  const std::vector<std::string> args = {"train", "--model", interrupted.string(), "--epochs", "40", "--batch-size", "4",
                                         "--checkpoint-every", "100", "--threads", "2"};
  auto epochs_logged = [&] {
    std::ifstream log(interrupted / "train_log.csv");
    int lines = 0;
    for (std::string line; std::getline(log, line);) ++lines;
    return lines - 1;
  };
  const testing::SignalledRun run = testing::signal_ledvae_when(args, [&] { return epochs_logged() >= 2; }, SIGTERM, 60);
  ASSERT_TRUE(run.ready) << run.output;
  EXPECT_EQ(run.exit_code, 128 + SIGTERM) << run.output;
  const int completed = epochs_logged();
  ASSERT_GE(completed, 2);
  ASSERT_LT(completed, 40) << "the run finished before the signal";
  EXPECT_NE(run.output.find("interrupted by SIGTERM in epoch " + std::to_string(completed + 1) + "; the checkpoint holds epoch " +
                            std::to_string(completed)),
            std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("--resume` continues from epoch " + std::to_string(completed + 1)), std::string::npos) << run.output;
  EXPECT_EQ(read_file_bytes(interrupted / "network.pt"), network_before) << "an interrupted run writes no network";
  const auto state = nlohmann::json::parse(read_file_bytes(interrupted / "checkpoint" / "state.json"));
  EXPECT_EQ(state["epoch"].get<int>(), completed);
  for (const auto& entry : fs::directory_iterator(interrupted)) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name.find(".tmp-") == std::string::npos && name.find(".partial-") == std::string::npos && name.find(".lock") == std::string::npos)
        << entry.path();
  }
  // Resumed to one epoch more, it ends where an uninterrupted run of that length ends.
  const std::string more = " --epochs " + std::to_string(completed + 1) + " --checkpoint-every 100 --threads 2";
  const auto resumed = run_ledvae("train --model " + interrupted.string() + more + " --resume");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  ASSERT_EQ(run_ledvae("train --model " + straight.string() + more + " --batch-size 4").exit_code, 0);
  const auto a = TrainedModel::load(straight), b = TrainedModel::load(interrupted);
  const std::vector<Vertices> meshes = {read_mesh(mesh(7)).V, read_mesh(mesh(8)).V};
  EXPECT_LT((a->encode(meshes) - b->encode(meshes)).cwiseAbs().maxCoeff(), 1e-6);
}

}  // namespace
}  // namespace ledvae
