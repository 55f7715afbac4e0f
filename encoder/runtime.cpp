#include "encoder/runtime.h"

#include <torch/torch.h>

#include <dlfcn.h>
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <sstream>
#include <thread>
#include <vector>

#include "analysis/core/enum_names.h"
#include "analysis/core/errors.h"

namespace ledvae {

void keep_freed_memory() {
  // Network activations are tens of MiB each and are allocated and freed every iteration. glibc
  // serves such blocks with mmap and returns them on free, so every iteration page-faults them in
  // again (about 2.4 ms per MiB in a VM: 0.2 s for one 93 MiB spiral gather). Serving them from the
  // heap and never trimming it keeps the pages: the process keeps its peak footprint instead.
  static const bool done = [] {
    mallopt(M_MMAP_MAX, 0);
    mallopt(M_TRIM_THRESHOLD, -1);
    return true;
  }();
  (void)done;
}

// LibTorch parallelises each operation over its own OpenMP threads and calls BLAS from inside them;
// OpenBLAS (libblas.so.3, set up by setup.sh) starts as many threads again, and the two sets of
// busy-waiting threads fight over the cores: a FLAME training iteration at batch 4 took 0.29 s with
// 2 + 2 threads on 2 cores and 0.09 s with OpenBLAS kept to one (README, Performance). Found by
// name, so that any other libblas.so.3 works unchanged.
void keep_blas_single_threaded() {
  using SetThreads = void (*)(int);
  if (auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(1);
}

void configure_torch(const TorchRuntime& runtime) {
  if (runtime.threads < 0) throw UsageError("--threads must be 0 (all cores) or positive");
  keep_freed_memory();
  keep_blas_single_threaded();
  const int threads = runtime.threads > 0 ? runtime.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  torch::set_num_threads(threads);
  if (runtime.device == Device::Cuda && !torch::cuda::is_available())
    throw UsageError("--device cuda: this LibTorch build has no CUDA support or no GPU is visible; use --device cpu");
}

constexpr EnumName<Device> kDeviceNames[] = {{Device::Cpu, "cpu"}, {Device::Cuda, "cuda"}};

Device parse_device(const std::string& name) { return parse_enum(kDeviceNames, name, "--device"); }
const char* device_name(Device device) { return enum_name(kDeviceNames, device); }

std::string blas_library() {
  void* sgemm = dlsym(RTLD_DEFAULT, "sgemm_");
  Dl_info info{};
  if (!sgemm || !dladdr(sgemm, &info) || !info.dli_fname) return "unknown";
  std::error_code error;
  const std::filesystem::path resolved = std::filesystem::canonical(info.dli_fname, error);
  std::string out = error ? std::string(info.dli_fname) : resolved.string();
  using Config = char* (*)();
  if (auto config = reinterpret_cast<Config>(dlsym(RTLD_DEFAULT, "openblas_get_config"))) out += std::string(" (OpenBLAS ") + config() + ")";
  return out;
}

int parallel_kernel_threads() {
  const int64_t n = torch::get_num_threads();
  std::vector<int> used(static_cast<size_t>(n), 0);
  at::parallel_for(0, n, 1, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) used[static_cast<size_t>(i)] = at::get_thread_num();
  });
  std::sort(used.begin(), used.end());
  return static_cast<int>(std::unique(used.begin(), used.end()) - used.begin());
}

double measured_sgemm_gflops() {
  // The way the network multiplies: BLAS on one thread, one product per LibTorch thread at once.
  const int64_t n = 2048, threads = torch::get_num_threads();
  std::vector<torch::Tensor> a, b, c;
  for (int64_t t = 0; t < threads; ++t) {
    a.push_back(torch::randn({n, n}));
    b.push_back(torch::randn({n, n}));
    c.push_back(torch::mm(a.back(), b.back()));  // warm-up
  }
  std::vector<double> seconds;
  for (int r = 0; r < 3; ++r) {
    const auto start = std::chrono::steady_clock::now();
    at::parallel_for(0, threads, 1, [&](int64_t begin, int64_t end) {
      for (int64_t t = begin; t < end; ++t) torch::mm_out(c[t], a[t], b[t]);
    });
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::sort(seconds.begin(), seconds.end());
  return 2.0 * n * n * n * threads / seconds[1] / 1e9;
}

std::string torch_summary() {
  std::ostringstream out;
  out << "LibTorch " << TORCH_VERSION_MAJOR << "." << TORCH_VERSION_MINOR << "." << TORCH_VERSION_PATCH
      << ", intra-op threads " << torch::get_num_threads() << ", CUDA "
      << (torch::cuda::is_available() ? "available (" + std::to_string(torch::cuda::device_count()) + " devices)"
                                      : std::string("not available"));
  // A 512x512 float matrix product shows which BLAS LibTorch reaches (reference BLAS is ~7x slower).
  const auto a = torch::ones({512, 512});
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 8; ++i) (void)torch::mm(a, a);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out << ", kernels on " << parallel_kernel_threads() << " threads, matrix product " << static_cast<int>(8 * 2.0 * 512 * 512 * 512 / seconds / 1e9) << " GFLOP/s, BLAS " << blas_library();
  return out.str();
}

}  // namespace ledvae
