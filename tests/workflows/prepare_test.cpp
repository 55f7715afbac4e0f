#include "workflows/prepare.h"

#include <gtest/gtest.h>

#include <functional>
#include <map>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "test_support.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;

// Every file of a model directory but model.json (which records the command line) as bytes, by relative path.
std::map<std::string, std::string> model_files(const fs::path& model) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(model))
    if (e.is_regular_file() && e.path().filename() != "model.json")
      files[fs::relative(e.path(), model).string()] = read_file_bytes(e.path());
  return files;
}

// kill -9 in the middle of `prepare`, then the same command: the complete model directory, byte for byte
// the one an uninterrupted run writes, and no staging folder or lock left beside it.
TEST(Prepare, AKilledRunLeavesNothingThatStopsTheSameCommand) {
  testing::ScratchDir dir;
  ASSERT_EQ(testing::run_ledvae("phantom --out " + (dir / "ph").string()).exit_code, 0);
  ASSERT_EQ(testing::run_ledvae("synth --template " + (dir / "ph" / "phantom.ply").string() + " --palette " +
                                (dir / "ph" / "palette.csv").string() + " --subjects 300 --seed 3 --out " + (dir / "pop").string())
                .exit_code,
            0);
  auto prepare = [&](const std::string& out) {
    return std::vector<std::string>{"prepare", "--template", (dir / "ph" / "phantom.ply").string(), "--palette",
                                    (dir / "ph" / "palette.csv").string(), "--subjects", (dir / "pop" / "subjects.csv").string(),
                                    "--eigen-k", "30", "--out", (dir / out).string()};
  };
  auto command = [&](const std::string& out) {
    std::string line;
    for (const std::string& a : prepare(out)) line += a + " ";
    return line;
  };
  ASSERT_EQ(testing::run_ledvae(command("straight")).exit_code, 0);
  auto staged = [&] {
    for (const auto& e : fs::directory_iterator(dir.path()))
      if (e.path().filename().string().rfind(".killed.partial-", 0) == 0) return true;
    return false;
  };
  ASSERT_TRUE(testing::kill_ledvae_when(prepare("killed"), staged, 60));
  EXPECT_FALSE(fs::exists(dir / "killed" / "model.json"));
  const auto r = testing::run_ledvae(command("killed"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(model_files(dir / "killed"), model_files(dir / "straight"));
  for (const auto& e : fs::directory_iterator(dir.path())) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name.find(".partial-") == std::string::npos && name.find(".lock") == std::string::npos) << name;
  }
}

// The library refuses what the command refuses, before it reads anything (the template does not exist).
TEST(Prepare, OutOfRangeOptionsAreRefusedByTheLibraryNamingTheOption) {
  const auto message = [](const std::function<void(PrepareOptions&)>& change) {
    PrepareOptions p;
    p.template_file = "/nonexistent/template.ply";
    change(p);
    try {
      prepare_model(p);
    } catch (const UsageError& e) {
      return std::string(e.what());
    } catch (const std::exception& e) {
      return std::string("not a UsageError: ") + e.what();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message([](PrepareOptions& p) { p.eigen_k = 0; }), "--eigen-k must be at least 1");
  EXPECT_EQ(message([](PrepareOptions& p) { p.selection.kappa = 0; }), "--kappa must be at least 1");
  EXPECT_EQ(message([](PrepareOptions& p) { p.selection.remove_first = -1; }), "--remove-first must be non-negative");
  EXPECT_EQ(message([](PrepareOptions& p) { p.std_floor_fraction = 1.5; }), "--std-floor must be in [0, 1]");
  EXPECT_EQ(message([](PrepareOptions& p) { p.mm_per_unit = 0.0; }), "--mm-per-unit must be positive");
  EXPECT_EQ(message([](PrepareOptions& p) { p.dilation = 0; }), "--spiral-length and --dilation must be at least 1");
  EXPECT_EQ(message([](PrepareOptions& p) { p.sampling = {4, 0}; }), "--sampling: every pooling factor must be at least 1");
  // In range, the same options get as far as the template.
  EXPECT_NE(message([](PrepareOptions&) {}), "accepted");
  EXPECT_EQ(message([](PrepareOptions&) {}).rfind("not a UsageError", 0), 0u);
  // The command says the same.
  const testing::CommandResult r = testing::run_ledvae("prepare --template /nonexistent.ply --data /nonexistent --out /tmp/x --eigen-k 0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--eigen-k must be at least 1"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace ledvae
