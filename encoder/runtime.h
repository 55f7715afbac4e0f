// LibTorch runtime settings shared by every command that runs a network: the intra-op thread count
// (--threads, 0 = all cores) and the device (--device cpu|cuda, cuda only where LibTorch has it).
#pragma once
#include <string>

namespace ledvae {

enum class Device { Cpu, Cuda };
Device parse_device(const std::string& name);  // "cpu" or "cuda"; UsageError naming --device otherwise
const char* device_name(Device device);

struct TorchRuntime {
  Device device = Device::Cpu;
  int threads = 0;
};

// Applies the thread count and checks the device; UsageError for an unknown or unavailable device.
// Also makes freed memory stay in the process (see keep_freed_memory).
void configure_torch(const TorchRuntime& runtime);
// One paragraph for `ledvae info`: LibTorch version, threads, CUDA availability, BLAS in use.
std::string torch_summary();
void keep_freed_memory();
// The BLAS library LibTorch's matrix products reach: the file that provides sgemm_ (symbolic links resolved, so
// Debian's libblas.so.3 alternative shows as e.g. .../openblas-pthread/libblas.so.3), with OpenBLAS's own
// configuration string where it is OpenBLAS; "unknown" if no loaded library exports sgemm_.
std::string blas_library();
// How many threads the library's own kernels (at::parallel_for in network.cpp) run on at LibTorch's current
// setting: 1 where the encoder was compiled without OpenMP, whatever the setting (encoder/CMakeLists.txt).
int parallel_kernel_threads();
// This machine's single-precision matrix product rate at LibTorch's current threads T: T 2048 x 2048 x 2048
// products at once, one a thread (as the network runs its own), median of three (the floor of its products).
double measured_sgemm_gflops();

}  // namespace ledvae
