// File-system helpers: atomic writes (temporary name in the same folder, then rename), whole-file
// reads with errors that name the file, and staged output folders that appear only when complete.
#pragma once
#include <filesystem>
#include <functional>
#include <memory>
#include <ostream>
#include <string>

namespace ledvae {

namespace fs = std::filesystem;

// Reads the whole file as bytes; InputError naming the file if it cannot be opened.
std::string read_file_bytes(const fs::path& path);

// Calls write(stream) on a temporary file beside `path`, flushes, and renames it onto `path`.
// On any exception the temporary file is removed and `path` is left as it was.
void write_file_atomically(const fs::path& path, const std::function<void(std::ostream&)>& write);
// The same for writers that take a file name (e.g. a serialiser): write(temporary) must create the
// temporary file, which is then renamed onto `path`.
void replace_file_atomically(const fs::path& path, const std::function<void(const fs::path& temporary)>& write);

// An advisory lock (flock) on a destination, held by one process at a time: a lock file
// `.<name>.lock` beside it, holding the owner's pid, removed on release. A second process that asks
// for the same destination is refused (InputError naming the owner) instead of interleaving its
// writes. The lock dies with its process, so a killed run never blocks the next one.
class DestinationLock {
 public:
  explicit DestinationLock(const fs::path& destination);
  DestinationLock(const DestinationLock&) = delete;
  DestinationLock& operator=(const DestinationLock&) = delete;
  ~DestinationLock();

 private:
  fs::path file_;
  int fd_ = -1;
};

// What a killed run (kill -9) left beside or inside `folder`'s parent for this destination: staged
// folders and temporary files of processes that are gone are removed, and a previous output that was
// moved aside mid-commit (`.<name>.old-*` while the destination is missing) is put back. Call it while
// holding the destination's lock.
void recover_interrupted_writes(const fs::path& destination);
// Temporary files of dead processes inside a folder (a model directory after a killed `train`).
void remove_stale_temporaries(const fs::path& folder);

// A folder built under a temporary name beside its destination and moved into place by commit().
// Destroying it without commit() removes everything written so far. Holds the destination's lock
// from construction to destruction, and first recovers what an interrupted run left.
class StagedDirectory {
 public:
  // Refuses (InputError) a destination that exists and is not empty unless replace_existing, and a
  // destination another process is writing.
  StagedDirectory(fs::path destination, bool replace_existing);
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;
  ~StagedDirectory();

  const fs::path& path() const { return staging_; }        // write here
  const fs::path& destination() const { return destination_; }
  void commit();                                           // replaces the destination

 private:
  fs::path destination_;
  std::unique_ptr<DestinationLock> lock_;
  fs::path staging_;
  bool committed_ = false;
};

// Lower-case extension with the dot ("ply", "obj"); empty when there is none.
std::string lower_extension(const fs::path& path);

}  // namespace ledvae
