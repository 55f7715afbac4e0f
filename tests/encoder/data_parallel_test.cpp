// Data-parallel training (trainer.h, training_group.h) through the binary, two ranks on localhost: the
// same weights as one process with the whole batch, after one iteration and after a hundred; a rank killed
// mid-run stops the other with a clear error, leaves a sound checkpoint, and a restart (at another world
// size) resumes from it.
#include <gtest/gtest.h>
#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>

#include "analysis/core/files.h"
#include "encoder/model_config.h"
#include "encoder/network.h"
#include "encoder/tiny_model.h"
#include "encoder/local_port.h"
#include "encoder/training_group.h"
#include "encoder/torch_io.h"
#include "test_support.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::TinyModel;


// Runs a bash script; its exit status and its output.
testing::CommandResult bash(const fs::path& dir, const std::string& script) {
  const fs::path file = dir / "script.sh";
  testing::write_text(file, "set -u\nL=\"" + std::string(LEDVAE_BINARY) + " --quiet\"\n" + script);
  testing::CommandResult r;
  FILE* pipe = ::popen(("bash " + file.string() + " 2>&1").c_str(), "r");
  char buffer[4096];
  for (size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) r.output.append(buffer, n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// `ledvae train ARGS` as two ranks on localhost (rank 1 in the background); exits "0 0" when both succeed.
std::string two_ranks(const fs::path& model, const std::string& args) {
  const std::string common = "train --model " + model.string() + " " + args + " --world-size 2 --master 127.0.0.1:" +
                             std::to_string(testing::free_local_port()) + " --timeout-minutes 2";
  return "timeout 600 $L " + common + " --rank 1 > " + (model / "rank1.txt").string() + " 2>&1 & one=$!\n" +
         "timeout 600 $L " + common + " --rank 0 > " + (model / "rank0.txt").string() + " 2>&1; zero=$?\n" +
         "wait $one; one=$?\necho \"exits $zero $one\"; cat " + (model / "rank0.txt").string() + " " + (model / "rank1.txt").string() + "\n";
}

struct WeightGap {
  double max_abs = 0, relative = 0;  // max |a - b| over every weight; ||a - b|| / ||a||
};
WeightGap weight_gap(const fs::path& a, const fs::path& b) {
  const PreparedModel prepared = read_prepared_model(a);
  const ModelConfig config = model_config_from_manifest(prepared, a);
  LedVaeNetwork na(prepared, config.shape), nb(prepared, config.shape);
  load_weights(*na, a / "network.pt");
  load_weights(*nb, b / "network.pt");
  const auto pa = na->parameters(), pb = nb->parameters();
  double difference = 0, norm = 0;
  WeightGap gap;
  for (size_t i = 0; i < pa.size(); ++i) {
    gap.max_abs = std::max(gap.max_abs, (pa[i] - pb[i]).abs().max().item<double>());
    difference += (pa[i] - pb[i]).pow(2).sum().item<double>();
    norm += pa[i].pow(2).sum().item<double>();
  }
  gap.relative = std::sqrt(difference / norm);
  return gap;
}

// 20 training meshes: --batch-size 20 is one iteration an epoch, 4 is five.
constexpr const char* kLedVae = "--arch led-vae --early-stopping 0 --threads 1 --seed 5";

TEST_F(TinyModel, TwoRanksReachTheWeightsOfOneProcessWithTheWholeBatch) {
  if (!testing::ledvae_binary_built() || !gloo_available()) GTEST_SKIP() << "needs the ledvae binary, built with c10d/Gloo";
  for (const auto& [name, args] : std::vector<std::pair<std::string, std::string>>{
           {"one_iteration", " --epochs 1 --batch-size 20 --warmup-epochs 0"}, {"hundred_iterations", " --epochs 20 --batch-size 4"}}) {
    const fs::path single = fresh_copy("dp_single_" + name), ranks = fresh_copy("dp_ranks_" + name);
    const auto one = testing::run_ledvae("train --model " + single.string() + " " + kLedVae + args + " --checkpoint-every 100");
    ASSERT_EQ(one.exit_code, 0) << one.output;
    const auto two = bash(ranks, two_ranks(ranks, std::string(kLedVae) + args + " --checkpoint-every 100"));
    ASSERT_NE(two.output.find("exits 0 0"), std::string::npos) << two.output;
    // Only rank 0 wrote: one log of the epochs, no file of rank 1's.
    const WeightGap gap = weight_gap(single, ranks);
    std::printf("%s: max |w1 - w2| %.3g, ||w1 - w2|| / ||w1|| %.3g\n", name.c_str(), gap.max_abs, gap.relative);
    // The shards' float sums differ from the whole batch's in the last bits, nothing more (measured: 1.2e-7
    // relative, 2.3e-6 at most after one iteration; 7.6e-8 and 5.8e-7 after a hundred). Adam's first step
    // moves a weight by lr = 1e-3 in the sign of its gradient, so a gradient at rounding level could flip one
    // by 2e-3: none did; a routing or averaging error moves them by the step itself.
    EXPECT_LT(gap.relative, 1e-5) << name;
    EXPECT_LT(gap.max_abs, 1e-4) << name;
    const nlohmann::json manifest = nlohmann::json::parse(read_file_bytes(ranks / "model.json"));
    EXPECT_EQ(manifest.at("training").at("world_size").get<int>(), 2);
  }
}

TEST_F(TinyModel, KillingOneRankStopsTheOtherAndTheCheckpointResumesAtAnotherWorldSize) {
  if (!testing::ledvae_binary_built() || !gloo_available()) GTEST_SKIP() << "needs the ledvae binary, built with c10d/Gloo";
  const fs::path m = fresh_copy("dp_killed");
  const std::string network_before = read_file_bytes(m / "network.pt");
  const std::string args = std::string(kLedVae) + " --batch-size 4 --checkpoint-every 2";
  const std::string common = "train --model " + m.string() + " " + args + " --epochs 200 --world-size 2 --master 127.0.0.1:" +
                             std::to_string(testing::free_local_port()) + " --timeout-minutes 2";
  const fs::path state = m / "checkpoint" / "state.json";
  // rank 1 started directly (not under timeout) so that $! is its own pid
  const auto r = bash(m, "$L " + common + " --rank 1 > /dev/null 2>&1 & one=$!\n" +
                         "timeout 600 $L " + common + " --rank 0 > " + (m / "rank0.txt").string() + " 2>&1 & zero=$!\n" +
                         "for i in $(seq 6000); do [[ -f " + state.string() + " ]] && break; kill -0 $zero || break; sleep 0.05; done\n" +
                         "kill -9 $one; wait $zero; echo \"rank 0 exit $?\"; cat " + (m / "rank0.txt").string() + "\n");
  std::printf("%s", r.output.c_str());  // what the user sees
  EXPECT_NE(r.output.find("rank 0 exit 6"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("another rank stopped"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--resume"), std::string::npos) << r.output;
  EXPECT_TRUE(read_file_bytes(m / "network.pt") == network_before) << "network.pt changed";
  const nlohmann::json saved = nlohmann::json::parse(read_file_bytes(state));
  const int epoch = saved.at("epoch").get<int>();
  EXPECT_GE(epoch, 2);
  EXPECT_LT(epoch, 200);
  // One process resumes the two ranks' checkpoint (any world size whose ranks divide the batch).
  const auto resumed = testing::run_ledvae("train --model " + m.string() + " " + args + " --epochs " + std::to_string(epoch + 2) + " --resume");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("resuming after epoch " + std::to_string(epoch)), std::string::npos) << resumed.output;
}

// A scheduler's SIGTERM reaches every rank: each exits 143, rank 0 having kept the last completed epoch.
TEST_F(TinyModel, SigtermToEveryRankStopsThemAsSignalledWithACheckpoint) {
  if (!testing::ledvae_binary_built() || !gloo_available()) GTEST_SKIP() << "needs the ledvae binary, built with c10d/Gloo";
  const fs::path m = fresh_copy("dp_sigterm");
  const std::string common = "train --model " + m.string() + " " + kLedVae + " --batch-size 4 --checkpoint-every 100 --epochs 200 " +
                             "--world-size 2 --master 127.0.0.1:" + std::to_string(testing::free_local_port()) + " --timeout-minutes 2";
  const fs::path log = m / "train_log.csv";
  fs::remove(log);  // the copy's own training's: wait for this run's first epoch
  const auto r = bash(m, "$L " + common + " --rank 1 > " + (m / "rank1.txt").string() + " 2>&1 & one=$!\n" +
                         "$L " + common + " --rank 0 > " + (m / "rank0.txt").string() + " 2>&1 & zero=$!\n" +
                         "for i in $(seq 6000); do [[ -f " + log.string() + " ]] && break; kill -0 $zero || break; sleep 0.05; done\n" +
                         "kill -TERM $one $zero; wait $zero; z=$?; wait $one; echo \"exits $z $?\"; cat " + (m / "rank0.txt").string() + "\n");
  EXPECT_NE(r.output.find("exits 143 143"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("interrupted by SIGTERM"), std::string::npos) << r.output;
  const nlohmann::json saved = nlohmann::json::parse(read_file_bytes(m / "checkpoint" / "state.json"));
  EXPECT_GE(saved.at("epoch").get<int>(), 1);
}

TEST_F(TinyModel, DataParallelOptionsAreCheckedBeforeAnyRankWaits) {
  if (!testing::ledvae_binary_built()) GTEST_SKIP() << "needs the ledvae binary";
  const std::string m = model().string();
  for (const char* bad : {"--world-size 2", "--rank 1", "--world-size 2 --rank 2", "--world-size 2 --rank 0 --master nohost",
                                 "--distributed --world-size 2", "--world-size 2 --rank 0 --timeout-minutes 0"}) {
    const auto r = testing::run_ledvae("train --model " + m + " " + bad);
    EXPECT_EQ(r.exit_code, 2) << bad << "\n" << r.output;
  }
  const auto odd = testing::run_ledvae("train --model " + m + " --batch-size 3 --world-size 2 --rank 1 --master 127.0.0.1:" + std::to_string(testing::free_local_port()));
  EXPECT_EQ(odd.exit_code, 2) << odd.output;
  EXPECT_NE(odd.output.find("not a multiple of the world size"), std::string::npos) << odd.output;
  const auto pca = testing::run_ledvae("train --model " + m + " --arch pca --world-size 2 --rank 0");
  EXPECT_EQ(pca.exit_code, 2) << pca.output;
}

}  // namespace
}  // namespace ledvae
