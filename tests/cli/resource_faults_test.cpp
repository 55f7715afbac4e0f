// What the user sees when the machine refuses: a file-size limit or a full disk mid-write, a read-only
// output location, an address-space limit smaller than the job. Each is a one-line refusal with its own
// exit code, and nothing half-written is left behind. (Signals: cli/register_cli_test.cpp and
// studies/associate_study_test.cpp; the trainer's checkpoint on SIGTERM: encoder tests.)
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>

#include "analysis/core/files.h"
#include "test_support.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::line_count;
using testing::run_ledvae;
using testing::ScratchDir;

// Every entry of `dir`, for before/after comparisons.
std::vector<std::string> listing(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(dir)) names.push_back(fs::relative(e.path(), dir).string());
  std::sort(names.begin(), names.end());
  return names;
}

// Past the file-size limit (ulimit -f, as a full disk or a quota) a write fails: exit 3 naming the file,
// nothing half-written left, and a folder it was to replace untouched.
TEST(ResourceFaults, AWriteThatHitsTheFileSizeLimitIsExit3AndLeavesNothing) {
  ScratchDir dir;
  ASSERT_EQ(run_ledvae("phantom --vertices 1300 --out " + (dir / "kept").string()).exit_code, 0);
  const std::string before = read_file_bytes(dir / "kept" / "phantom.ply");
  const CommandResult r = run_ledvae("phantom --vertices 20000 --force --out " + (dir / "kept").string(), "ulimit -f 64;");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("phantom.ply: write failed (File too large)"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
  EXPECT_EQ(read_file_bytes(dir / "kept" / "phantom.ply"), before);
  const CommandResult fresh = run_ledvae("phantom --vertices 20000 --out " + (dir / "new").string(), "ulimit -f 64;");
  EXPECT_EQ(fresh.exit_code, 3) << fresh.output;
  EXPECT_FALSE(fs::exists(dir / "new"));
  for (const auto& entry : fs::directory_iterator(dir.path()))
    EXPECT_EQ(entry.path().filename(), "kept") << "left behind: " << entry.path();
}

// The shell prefix that makes `folder` read-only for the command after it: a read-only bind mount in a
// private mount namespace when we are root (root writes through permission bits), else mode 0555.
// Empty when neither is possible here.
std::string read_only_prefix(const fs::path& folder) {
  if (::geteuid() != 0) {
    fs::permissions(folder, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read | fs::perms::group_exec |
                                fs::perms::others_read | fs::perms::others_exec);
    return "";
  }
  if (std::system("unshare -m true 2>/dev/null") != 0) return "unavailable";
  return "unshare -m sh -c 'mount --bind \"$1\" \"$1\" && mount -o remount,ro,bind \"$1\" \"$1\" && shift && exec \"$@\"' sh " + folder.string();
}

// A model on a read-only share serves encode and generate; every command that would write into a
// read-only place is refused before it works, naming the folder and the system's reason (exit 3).
TEST(ResourceFaults, AReadOnlyLocationIsRefusedNamingItAndAReadOnlyModelStillServes) {
  ScratchDir dir;
  const fs::path shared = dir / "share", out = dir / "out";
  fs::create_directories(out);
  ASSERT_EQ(run_ledvae("phantom --vertices 3000 --out " + (dir / "ph").string()).exit_code, 0);
  const std::string tmpl = " --template " + (dir / "ph" / "phantom.ply").string() + " --palette " + (dir / "ph" / "palette.csv").string();
  ASSERT_EQ(run_ledvae("synth" + tmpl + " --subjects 30 --seed 3 --factors-per-region 2 --out " + (shared / "pop").string()).exit_code, 0);
  ASSERT_EQ(run_ledvae("prepare --kappa 3" + tmpl + " --data " + (shared / "pop" / "meshes").string() + " --out " + (shared / "model").string()).exit_code, 0);
  ASSERT_EQ(run_ledvae("train --arch pca --model " + (shared / "model").string()).exit_code, 0);
  const std::vector<std::string> before = listing(shared);
  const std::string model = (shared / "model").string();
  const std::string ro = read_only_prefix(shared);
  if (ro == "unavailable") GTEST_SKIP() << "root without a private mount namespace (unshare -m): cannot make a folder read-only here";

  const CommandResult encoded = run_ledvae("encode --model " + model + " --scans " + (shared / "pop" / "meshes").string() + " --out " +
                                               (out / "codes.csv").string(), ro);
  EXPECT_EQ(encoded.exit_code, 0) << encoded.output;
  const CommandResult generated = run_ledvae("generate --model " + model + " --random 2 --out " + (out / "gen").string(), ro);
  EXPECT_EQ(generated.exit_code, 0) << generated.output;

  const std::string refused_reason = ::geteuid() == 0 ? "(Read-only file system)" : "(Permission denied)";
  for (const std::string& args : {"encode --model " + model + " --scans " + (shared / "pop" / "meshes").string() + " --out " + (shared / "codes.csv").string(),
                                  "study normality --table " + (out / "codes.csv").string() + " --out " + (shared / "normality").string(),
                                  "study normality --table " + (out / "codes.csv").string() + " --out " + (shared / "new" / "deeper").string(),
                                  "train --arch pca --model " + model, "generate --model " + model + " --random 2 --out " + (shared / "gen").string()}) {
    const CommandResult r = run_ledvae(args, ro);
    EXPECT_EQ(r.exit_code, 3) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(": cannot write in this folder " + refused_reason + "; choose an output location you can write to"), std::string::npos)
        << args << "\n" << r.output;
    EXPECT_NE(r.output.find(shared.string()), std::string::npos) << args << "\n" << r.output;
    EXPECT_EQ(r.output.find("internal error"), std::string::npos) << args << "\n" << r.output;
  }
  if (::geteuid() != 0) fs::permissions(shared, fs::perms::owner_all, fs::perm_options::add);
  EXPECT_EQ(listing(shared), before);
}

// An address-space limit (ulimit -v, a scheduler's memory limit) smaller than training a full-resolution
// UHM head needs: one line saying so with the sizes (exit 5), no stack trace, the model directory as it was.
TEST(ResourceFaults, AnAddressSpaceLimitTooSmallForAUhmModelIsOneLineExit5) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer reserves terabytes of address space for its shadow memory: no ulimit -v under it";
#endif
  LEDVAE_REQUIRE_SHARED_TEMPLATE(uhm, "head_uhm71926.ply");
  ScratchDir dir;
  const std::string tmpl = " --template " + uhm.string() + " --palette " + (uhm.parent_path() / "head_uhm71926.regions.csv").string();
  ASSERT_EQ(run_ledvae("synth" + tmpl + " --subjects 24 --seed 1 --out " + (dir / "pop").string()).exit_code, 0);
  ASSERT_EQ(run_ledvae("prepare" + tmpl + " --data " + (dir / "pop" / "meshes").string() + " --out " + (dir / "model").string()).exit_code, 0);
  const std::vector<std::string> before = listing(dir / "model");
  const std::string model_json = read_file_bytes(dir / "model" / "model.json");
  const CommandResult r = run_ledvae("train --preset reference --batch-size 8 --epochs 1 --model " + (dir / "model").string(), "ulimit -v 1500000;");
  EXPECT_EQ(r.exit_code, 5) << r.output;
  EXPECT_NE(r.output.find("ledvae train: out of memory: an allocation of "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("under an address-space limit of 1.4 GiB (ulimit -v); raise the limit"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("frame #"), std::string::npos) << r.output;  // LibTorch's stack trace
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
  EXPECT_LE(line_count(r.output), 2) << r.output;
  EXPECT_EQ(listing(dir / "model"), before);
  EXPECT_EQ(read_file_bytes(dir / "model" / "model.json"), model_json);
}

// Encode holds a bounded number of scans at a time: its peak memory does not grow with the number of
// scans (it held them all once: 10,000 FLAME meshes took 1.4 GB). 3,000 phantom meshes of 2,906
// vertices are 200 MB as doubles; the codes of 3,000 scans are a fraction of a megabyte.
TEST(ResourceFaults, EncodeMemoryStaysFlatAsTheScansGrowInNumber) {
  ScratchDir dir;
  ASSERT_EQ(run_ledvae("phantom --vertices 3000 --out " + (dir / "ph").string()).exit_code, 0);
  const std::string tmpl = " --template " + (dir / "ph" / "phantom.ply").string() + " --palette " + (dir / "ph" / "palette.csv").string();
  ASSERT_EQ(run_ledvae("synth" + tmpl + " --subjects 30 --seed 3 --factors-per-region 2 --out " + (dir / "pop").string()).exit_code, 0);
  ASSERT_EQ(run_ledvae("prepare --kappa 3" + tmpl + " --data " + (dir / "pop" / "meshes").string() + " --out " + (dir / "model").string()).exit_code, 0);
  std::vector<fs::path> meshes;
  for (const auto& e : fs::directory_iterator(dir / "pop" / "meshes")) meshes.push_back(e.path());
  std::sort(meshes.begin(), meshes.end());
  for (const int count : {300, 3000}) {
    const fs::path folder = dir / ("scans" + std::to_string(count));
    fs::create_directories(folder);
    for (int i = 0; i < count; ++i) fs::create_hard_link(meshes[static_cast<size_t>(i) % meshes.size()], folder / ("scan_" + std::to_string(10000 + i) + ".ply"));
  }
  const testing::MeasuredRun few = testing::run_ledvae_measured(
      {"encode", "--model", (dir / "model").string(), "--scans", (dir / "scans300").string(), "--out", (dir / "few.csv").string()});
  const testing::MeasuredRun many = testing::run_ledvae_measured(
      {"encode", "--model", (dir / "model").string(), "--scans", (dir / "scans3000").string(), "--out", (dir / "many.csv").string()});
  ASSERT_EQ(few.exit_code, 0) << few.output;
  ASSERT_EQ(many.exit_code, 0) << many.output;
  EXPECT_NE(many.output.find("encoded 3000 scans"), std::string::npos) << many.output;
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer keeps freed blocks in a quarantine of up to 256 MB to catch uses after free, so the process
  // grows with its allocations until the quarantine is full (measured: 766 MB for 300 scans, 879 MB for 3,000):
  // the bound is the Release build's; here the run is checked for memory errors and its codes below.
  std::printf("peak RSS under AddressSanitizer (not asserted): 300 scans %lld KiB, 3,000 %lld KiB\n", static_cast<long long>(few.peak_rss_kib),
              static_cast<long long>(many.peak_rss_kib));
#else
  EXPECT_LT(many.peak_rss_kib - few.peak_rss_kib, 40 * 1024) << "300 scans: " << few.peak_rss_kib << " KiB, 3,000: " << many.peak_rss_kib << " KiB";
#endif
  // The first 300 rows are the same codes, byte for byte, whichever batch they were encoded in.
  const std::string all_few = read_file_bytes(dir / "few.csv"), all_many = read_file_bytes(dir / "many.csv");
  EXPECT_EQ(all_many.substr(0, all_few.size()), all_few);
}

}  // namespace
}  // namespace ledvae
