#include "analysis/core/files.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "analysis/core/errors.h"
#include "test_support.h"

namespace ledvae {
namespace {

bool any_entry_containing(const fs::path& folder, const std::string& text) {
  for (const auto& entry : fs::directory_iterator(folder))
    if (entry.path().filename().string().find(text) != std::string::npos) return true;
  return false;
}

// flock conflicts between open file descriptions even inside one process, so the second lock here
// stands for a second process.
TEST(DestinationLock, ASecondWriterIsRefusedNamingTheFirstAndTheLockDiesWithIt) {
  testing::ScratchDir dir;
  {
    const DestinationLock first(dir / "results");
    try {
      DestinationLock second(dir / "results");
      ADD_FAILURE() << "the second lock was granted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("another ledvae process (pid " + std::to_string(::getpid()) + ") is writing it"),
                std::string::npos)
          << e.what();
    }
    EXPECT_THROW(StagedDirectory(dir / "results", true), InputError);
    EXPECT_TRUE(fs::exists(dir / ".results.lock"));
  }
  EXPECT_FALSE(fs::exists(dir / ".results.lock"));
  EXPECT_NO_THROW(DestinationLock(dir / "results"));
}

// What kill -9 leaves: a staged folder and a temporary file of a process that is gone (pid 999999999
// exceeds the kernel's pid_max), and the previous output moved aside between the two renames of a commit.
TEST(RecoverInterruptedWrites, RemovesDeadStagingAndRestoresTheMovedOutput) {
  testing::ScratchDir dir;
  fs::create_directories(dir / ".out.partial-999999999-0");
  testing::write_text(dir / ".out.partial-999999999-0" / "half.csv", "a\n");
  fs::create_directories(dir / ".out.old-999999999-1");
  testing::write_text(dir / ".out.old-999999999-1" / "summary.json", "{}\n");
  fs::create_directories(dir / ".other.partial-999999999-2");  // another destination's: not ours to touch
  recover_interrupted_writes(dir / "out");
  EXPECT_FALSE(fs::exists(dir / ".out.partial-999999999-0"));
  EXPECT_TRUE(fs::exists(dir / "out" / "summary.json"));
  EXPECT_FALSE(any_entry_containing(dir.path(), ".out.old-"));
  EXPECT_TRUE(fs::exists(dir / ".other.partial-999999999-2"));
  // A StagedDirectory recovers before it decides: the restored output counts as existing.
  fs::remove_all(dir / ".other.partial-999999999-2");
  fs::rename(dir / "out", dir / ".out.old-999999999-3");
  EXPECT_THROW(StagedDirectory(dir / "out", false), InputError);
  EXPECT_TRUE(fs::exists(dir / "out" / "summary.json"));
}

TEST(RemoveStaleTemporaries, OnlyThoseOfDeadProcesses) {
  testing::ScratchDir dir;
  testing::write_text(dir / ".network.pt.tmp-999999999-4", "x");
  const std::string own = ".train_log.csv.tmp-" + std::to_string(::getpid()) + "-0";
  testing::write_text(dir / own, "x");
  testing::write_text(dir / "network.pt", "x");
  remove_stale_temporaries(dir.path());
  EXPECT_FALSE(fs::exists(dir / ".network.pt.tmp-999999999-4"));
  EXPECT_TRUE(fs::exists(dir / own));
  EXPECT_TRUE(fs::exists(dir / "network.pt"));
}

}  // namespace
}  // namespace ledvae
