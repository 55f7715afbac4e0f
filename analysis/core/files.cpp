#include "analysis/core/files.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <vector>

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
// A folder we may not write in (read-only file system, no permission, disk quota): said of the folder,
// which is what the user must change, not of our temporary's name.
bool folder_refuses_writes(int error) { return error == EROFS || error == EACCES || error == EPERM || error == EDQUOT || error == ENOSPC; }

[[noreturn]] void throw_unwritable(const fs::path& folder, int error) {
  throw InputError((folder.empty() ? fs::path(".") : folder).string() + ": cannot write in this folder (" + std::strerror(error) +
                   "); choose an output location you can write to");
}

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
    errno = 0;
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      if (folder_refuses_writes(errno)) throw_unwritable(path.parent_path(), errno);
      throw InputError(path.string() + ": cannot open file for writing" + (errno ? std::string(" (") + std::strerror(errno) + ")" : ""));
    }
    errno = 0;
    write(out);
    out.flush();
    if (!out)
      throw InputError(path.string() + ": write failed (" + (errno ? std::strerror(errno) : "disk full?") +
                       "); nothing was written in its place");
  });
}

namespace {

bool process_alive(long pid) { return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM); }

// The pid in ".<name>.<tag>-<pid>-<n>", or 0 when `file` is not such a name for `name` and `tag`.
long temporary_owner(const std::string& file, const std::string& name, const std::string& tag) {
  const std::string prefix = "." + name + "." + tag + "-";
  if (file.rfind(prefix, 0) != 0) return 0;
  return std::strtol(file.c_str() + prefix.size(), nullptr, 10);
}

}  // namespace

DestinationLock::DestinationLock(const fs::path& destination) {
  const fs::path parent = destination.parent_path().empty() ? fs::path(".") : destination.parent_path();
  std::error_code created;
  fs::create_directories(parent, created);
  if (created) throw_unwritable(parent, created.value());
  file_ = parent / ("." + destination.filename().string() + ".lock");
  for (int attempt = 0; attempt < 100; ++attempt) {
    fd_ = ::open(file_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      if (folder_refuses_writes(errno)) throw_unwritable(parent, errno);
      throw InputError(file_.string() + ": cannot create the lock file (" + std::strerror(errno) + ")");
    }
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      char owner[32] = {0};
      const ssize_t n = ::pread(fd_, owner, sizeof owner - 1, 0);
      ::close(fd_);
      fd_ = -1;
      throw InputError(destination.string() + ": another ledvae process" + (n > 0 ? " (pid " + std::string(owner) + ")" : std::string()) +
                       " is writing it; wait for it to finish, or write elsewhere");
    }
    struct stat held, current;
    if (::fstat(fd_, &held) == 0 && ::stat(file_.c_str(), &current) == 0 && held.st_ino == current.st_ino) break;
    ::close(fd_);  // the previous owner removed the file between our open and our lock: take the new one
    fd_ = -1;
  }
  if (fd_ < 0) throw InputError(file_.string() + ": could not take the lock");
  const std::string pid = std::to_string(::getpid());
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) < 0) { /* the pid is only for the message */ }
}

DestinationLock::~DestinationLock() {
  if (fd_ < 0) return;
  ::unlink(file_.c_str());
  ::close(fd_);
}

void recover_interrupted_writes(const fs::path& destination) {
  const fs::path parent = destination.parent_path().empty() ? fs::path(".") : destination.parent_path();
  const std::string name = destination.filename().string();
  if (!fs::is_directory(parent)) return;
  std::vector<fs::path> partial, old;
  for (const auto& entry : fs::directory_iterator(parent)) {
    const std::string file = entry.path().filename().string();
    const long staged = temporary_owner(file, name, "partial"), moved = temporary_owner(file, name, "old");
    if (staged > 0 && !process_alive(staged)) partial.push_back(entry.path());
    if (moved > 0 && !process_alive(moved)) old.push_back(entry.path());
  }
  std::error_code ignored;
  for (const fs::path& p : partial) fs::remove_all(p, ignored);
  std::sort(old.begin(), old.end());
  for (const fs::path& p : old) {
    if (!fs::exists(destination)) fs::rename(p, destination);  // killed between the two renames of commit()
    else fs::remove_all(p, ignored);
  }
}

void remove_stale_temporaries(const fs::path& folder) {
  if (!fs::is_directory(folder)) return;
  std::vector<fs::path> stale;
  for (const auto& entry : fs::directory_iterator(folder)) {
    const std::string file = entry.path().filename().string();
    const size_t tag = file.rfind(".tmp-");
    if (file.empty() || file[0] != '.' || tag == std::string::npos) continue;
    const long pid = std::strtol(file.c_str() + tag + 5, nullptr, 10);
    if (pid > 0 && !process_alive(pid)) stale.push_back(entry.path());
  }
  std::error_code ignored;
  for (const fs::path& p : stale) fs::remove_all(p, ignored);
}

StagedDirectory::StagedDirectory(fs::path destination, bool replace_existing)
    : destination_(std::move(destination)) {
  if (destination_.filename().empty()) destination_ = destination_.parent_path();
  lock_ = std::make_unique<DestinationLock>(destination_);
  recover_interrupted_writes(destination_);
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
