// File-system helpers: atomic writes (temporary name in the same folder, then rename), whole-file
// reads with errors that name the file, and staged output folders that appear only when complete.
#pragma once
#include <filesystem>
#include <functional>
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

// A folder built under a temporary name beside its destination and moved into place by commit().
// Destroying it without commit() removes everything written so far.
class StagedDirectory {
 public:
  // Refuses (InputError) a destination that exists and is not empty unless replace_existing.
  StagedDirectory(fs::path destination, bool replace_existing);
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;
  ~StagedDirectory();

  const fs::path& path() const { return staging_; }        // write here
  const fs::path& destination() const { return destination_; }
  void commit();                                           // replaces the destination

 private:
  fs::path destination_;
  fs::path staging_;
  bool committed_ = false;
};

// Lower-case extension with the dot ("ply", "obj"); empty when there is none.
std::string lower_extension(const fs::path& path);

}  // namespace ledvae
