#include "analysis/core/files.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <sstream>

#include "analysis/core/errors.h"

namespace ledvae {

std::string read_file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open file for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError(path.string() + ": read error");
  return std::move(buffer).str();
}

namespace {
fs::path temporary_sibling(const fs::path& path, const char* tag) {
  static std::atomic<unsigned> counter{0};
  return path.parent_path() /
         ("." + path.filename().string() + "." + tag + "-" + std::to_string(::getpid()) + "-" +
          std::to_string(counter++));
}
}  // namespace

void replace_file_atomically(const fs::path& path, const std::function<void(const fs::path& temporary)>& write) {
  const fs::path tmp = temporary_sibling(path, "tmp");
  try {
    write(tmp);
    fs::rename(tmp, path);
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

void write_file_atomically(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  replace_file_atomically(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path.string() + ": cannot open file for writing");
    write(out);
    out.flush();
    if (!out) throw InputError(path.string() + ": write failed (disk full?)");
  });
}

StagedDirectory::StagedDirectory(fs::path destination, bool replace_existing)
    : destination_(std::move(destination)) {
  if (destination_.filename().empty()) destination_ = destination_.parent_path();
  if (fs::exists(destination_)) {
    if (!fs::is_directory(destination_))
      throw InputError(destination_.string() + ": exists and is not a folder");
    if (!fs::is_empty(destination_) && !replace_existing)
      throw InputError(destination_.string() +
                       ": folder exists and is not empty (use --force to replace it)");
  }
  if (!destination_.parent_path().empty()) fs::create_directories(destination_.parent_path());
  staging_ = temporary_sibling(destination_, "partial");
  fs::create_directories(staging_);
}

StagedDirectory::~StagedDirectory() {
  if (!committed_) {
    std::error_code ignored;
    fs::remove_all(staging_, ignored);
  }
}

void StagedDirectory::commit() {
  if (committed_) return;
  fs::path old;
  if (fs::exists(destination_)) {
    old = temporary_sibling(destination_, "old");
    fs::rename(destination_, old);
  }
  try {
    fs::rename(staging_, destination_);
  } catch (...) {
    if (!old.empty()) fs::rename(old, destination_);
    throw;
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old);
}

std::string lower_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

}  // namespace ledvae
