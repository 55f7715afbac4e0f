#include "workflows/prepare.h"

#include <gtest/gtest.h>

#include <map>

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

}  // namespace
}  // namespace ledvae
