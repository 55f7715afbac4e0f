// Helpers for the suites: scratch folders, the shared templates (skipped when ../shared is absent),
// running the ledvae binary and capturing its exit code and output.
#pragma once
#include <gtest/gtest.h>

#include <sys/types.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "analysis/geometry/mesh.h"

namespace ledvae::testing {

// A fresh empty folder under the system temp dir, removed at the end of the test.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// ../shared/data/templates/<name>, or an empty path when the shared folder is absent.
std::filesystem::path shared_template(const std::string& name);

#define LEDVAE_REQUIRE_SHARED_TEMPLATE(var, name)                                                       \
  const std::filesystem::path var = ::ledvae::testing::shared_template(name);                           \
  if (var.empty()) GTEST_SKIP() << "shared test data absent (" << LEDVAE_SHARED_DIR                      \
                                << "/data/templates/" << name << "); this test needs ../shared beside the project"

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};
// Whether this build has the ledvae binary (not the analysis-only build of the sanitized CI subset).
inline bool ledvae_binary_built() { return LEDVAE_BINARY[0] != '\0'; }
// env_prefix goes before the binary, e.g. "env -u DISPLAY".
CommandResult run_ledvae(const std::string& arguments, const std::string& env_prefix = "");

// `ledvae --quiet <args...>` with its peak resident memory (wait4's ru_maxrss).
struct MeasuredRun {
  int exit_code = -1;
  std::string output;
  long peak_rss_kib = 0;
};
MeasuredRun run_ledvae_measured(const std::vector<std::string>& args);

void write_text(const std::filesystem::path& path, const std::string& text);
int line_count(const std::string& text);  // newline characters

// Starts `ledvae --quiet <args...>` in the background, waits until `ready()` holds (polled every 2 ms,
// at most `timeout_s`), then sends it `signal` and waits for it to end (at most `timeout_s` more, then
// SIGKILL). `ready`: whether ready() held before the signal; exit_code: the exit status, or -1 when the
// signal ended the process; output: its stdout and stderr.
struct SignalledRun {
  bool ready = false;
  int exit_code = -1;
  std::string output;
};
SignalledRun signal_ledvae_when(const std::vector<std::string>& args, const std::function<bool()>& ready, int signal, double timeout_s = 60);
// The same with SIGKILL (kill -9); returns whether `ready()` held first.
bool kill_ledvae_when(const std::vector<std::string>& args, const std::function<bool()>& ready, double timeout_s = 60);
// The same for any command (argv[0] looked up in PATH), sending the signal to the process `whom(started)`
// names once it is non-zero (the started process itself when `whom` is empty).
SignalledRun signal_when(const std::vector<std::string>& command, const std::function<bool()>& ready, int signal,
                         const std::function<pid_t(pid_t started)>& whom, double timeout_s = 60);
// A child of `parent` whose environment holds `variable` ("NAME=value"), or 0: e.g. one rank of mpirun.
pid_t child_with_environment(pid_t parent, const std::string& variable);

// A decoded PNG (through VTK's reader): RGB(A) bytes, rows from the top of the image.
struct PngImage {
  int width = 0, height = 0, components = 0;  // width 0: not a readable PNG
  std::vector<unsigned char> bytes;
  const unsigned char* at(int x, int y_from_top) const {
    return bytes.data() + (static_cast<size_t>(y_from_top) * static_cast<size_t>(width) + static_cast<size_t>(x)) * components;
  }
};
PngImage read_png(const std::filesystem::path& file);

// The message of the InputError that f throws, or "" when it throws none.
std::string input_error_of(const std::function<void()>& f);

// An octahedron subdivided `levels` times (8 * 4^levels faces) and projected onto the sphere of `radius`
// about `centre`; faces wound counter-clockwise seen from outside (outward normals).
Mesh octahedron_sphere(double radius, const Eigen::RowVector3d& centre, int levels);

}  // namespace ledvae::testing
