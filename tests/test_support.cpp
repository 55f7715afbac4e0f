#include "test_support.h"

#include "analysis/core/errors.h"
#include "analysis/core/files.h"

#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <thread>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include <vtkImageData.h>
#include <vtkPNGReader.h>
#include <vtkSmartPointer.h>

extern char** environ;

namespace ledvae::testing {

ScratchDir::ScratchDir() {
  static std::atomic<int> counter{0};
  path_ = std::filesystem::temp_directory_path() /
          ("ledvae-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

ScratchDir::~ScratchDir() {
  if (std::getenv("LEDVAE_KEEP_SCRATCH")) {  // debugging a failure: the folder stays, and says where
    std::fprintf(stderr, "kept %s\n", path_.c_str());
    return;
  }
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

std::filesystem::path shared_template(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(LEDVAE_SHARED_DIR) / "data" / "templates" / name;
  return std::filesystem::exists(p) ? p : std::filesystem::path();
}

CommandResult run_ledvae(const std::string& arguments, const std::string& env_prefix) {
  const std::string command = env_prefix + " " + std::string(LEDVAE_BINARY) + " --quiet " + arguments + " 2>&1";
  CommandResult result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return result;
  char buffer[4096];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) result.output.append(buffer, n);
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

namespace {

// `command` started in the background (argv[0] looked up in PATH) with stdout and stderr into a
// temporary log; pid 0 when it could not be started.
struct LoggedProcess {
  pid_t pid = 0;
  std::string log_name;
};

LoggedProcess start_logged(std::vector<std::string> command) {
  std::vector<char*> argv;
  for (auto& a : command) argv.push_back(a.data());
  argv.push_back(nullptr);
  char log_name[] = "/tmp/ledvae-run-XXXXXX";
  const int log = ::mkstemp(log_name);
  LoggedProcess p;
  if (log < 0) return p;
  p.log_name = log_name;
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_adddup2(&files, log, 1);
  posix_spawn_file_actions_adddup2(&files, log, 2);
  if (posix_spawnp(&p.pid, command[0].c_str(), &files, nullptr, argv.data(), environ) != 0) p.pid = 0;
  posix_spawn_file_actions_destroy(&files);
  ::close(log);
  return p;
}

// The log's text, and the log removed.
std::string take_log(const LoggedProcess& p) {
  if (p.log_name.empty()) return "";
  std::string text = read_file_bytes(p.log_name);
  std::filesystem::remove(p.log_name);
  return text;
}

}  // namespace

SignalledRun signal_when(const std::vector<std::string>& command, const std::function<bool()>& ready, int signal,
                         const std::function<pid_t(pid_t started)>& whom, double timeout_s) {
  const LoggedProcess process = start_logged(command);
  SignalledRun run;
  if (process.pid > 0) {
    const pid_t pid = process.pid;
    pid_t target = 0;
    for (int i = 0; i < static_cast<int>(timeout_s * 500); ++i) {
      target = whom ? whom(pid) : pid;
      if ((run.ready = target > 0 && ready())) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    if (target > 0) ::kill(target, signal);
    int status = 0;
    bool ended = false;
    for (int i = 0; i < static_cast<int>(timeout_s * 500) && !ended; ++i) {
      ended = ::waitpid(pid, &status, WNOHANG) == pid;
      if (!ended) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    if (!ended) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
    }
    run.exit_code = ended && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  run.output = take_log(process);
  return run;
}

MeasuredRun run_ledvae_measured(const std::vector<std::string>& args) {
  std::vector<std::string> command = {LEDVAE_BINARY, "--quiet"};
  command.insert(command.end(), args.begin(), args.end());
  const LoggedProcess process = start_logged(command);
  MeasuredRun run;
  int status = 0;
  rusage usage{};
  if (process.pid > 0 && ::wait4(process.pid, &status, 0, &usage) == process.pid) {
    run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.peak_rss_kib = usage.ru_maxrss;
  }
  run.output = take_log(process);
  return run;
}

SignalledRun signal_ledvae_when(const std::vector<std::string>& args, const std::function<bool()>& ready, int signal, double timeout_s) {
  std::vector<std::string> command = {LEDVAE_BINARY, "--quiet"};
  command.insert(command.end(), args.begin(), args.end());
  return signal_when(command, ready, signal, nullptr, timeout_s);
}

pid_t child_with_environment(pid_t parent, const std::string& variable) {
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(entry.path() / "stat");
    std::string line;
    if (!std::getline(stat, line) || line.rfind(')') == std::string::npos) continue;
    std::istringstream after_name(line.substr(line.rfind(')') + 2));
    char state = 0;
    long ppid = 0;
    after_name >> state >> ppid;
    if (ppid != parent) continue;
    std::ifstream environment(entry.path() / "environ", std::ios::binary);
    std::string item;
    while (std::getline(environment, item, '\0'))
      if (item == variable) return static_cast<pid_t>(std::stol(name));
  }
  return 0;
}

bool kill_ledvae_when(const std::vector<std::string>& args, const std::function<bool()>& ready, double timeout_s) {
  return signal_ledvae_when(args, ready, SIGKILL, timeout_s).ready;
}

int line_count(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

PngImage read_png(const std::filesystem::path& file) {
  PngImage image;
  auto reader = vtkSmartPointer<vtkPNGReader>::New();
  if (!std::filesystem::exists(file) || !reader->CanReadFile(file.c_str())) return image;
  reader->SetFileName(file.c_str());
  reader->Update();
  vtkImageData* data = reader->GetOutput();
  int dims[3];
  data->GetDimensions(dims);
  image.width = dims[0];
  image.height = dims[1];
  image.components = data->GetNumberOfScalarComponents();
  image.bytes.resize(static_cast<size_t>(image.width) * static_cast<size_t>(image.height) * static_cast<size_t>(image.components));
  for (int y = 0; y < image.height; ++y) {  // VTK's rows start at the bottom
    const auto* row = static_cast<const unsigned char*>(data->GetScalarPointer(0, image.height - 1 - y, 0));
    std::copy_n(row, static_cast<size_t>(image.width) * static_cast<size_t>(image.components),
                image.bytes.begin() + static_cast<std::ptrdiff_t>(static_cast<size_t>(y) * static_cast<size_t>(image.width) * static_cast<size_t>(image.components)));
  }
  return image;
}

Mesh octahedron_sphere(double radius, const Eigen::RowVector3d& centre, int levels) {
  std::vector<Eigen::RowVector3d> points = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<Eigen::Vector3i> faces = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int, int>, int> middle;
    auto mid = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = middle.find(key);
      if (it != middle.end()) return it->second;
      points.push_back((points[static_cast<size_t>(a)] + points[static_cast<size_t>(b)]).normalized());
      return middle[key] = static_cast<int>(points.size() - 1);
    };
    std::vector<Eigen::Vector3i> finer;
    for (const auto& f : faces) {
      const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      finer.insert(finer.end(), {{f[0], ab, ca}, {ab, f[1], bc}, {ca, bc, f[2]}, {ab, bc, ca}});
    }
    faces = finer;
  }
  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = centre + radius * points[i];
  m.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) m.F.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
  return m;
}

std::string input_error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace ledvae::testing
