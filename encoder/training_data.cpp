#include "encoder/training_data.h"

#include <ATen/CPUGeneratorImpl.h>

#include <cstring>

#include "analysis/core/random.h"

namespace ledvae {

torch::Tensor batch_tensor(const CoordinateCache& cache, const std::vector<long long>& subjects, size_t first,
                           size_t count, const torch::Tensor& mean, const torch::Tensor& std, const torch::Device& device) {
  const int n = cache.vertex_count();
  torch::Tensor x = torch::empty({static_cast<int64_t>(count), n, 3});
  float* dst = x.data_ptr<float>();
  for (size_t b = 0; b < count; ++b)
    std::memcpy(dst + b * static_cast<size_t>(n) * 3, cache.subject_data(subjects[first + b]), sizeof(float) * n * 3);
  return ((x - mean) / std).to(device);
}

torch::Tensor iteration_noise(std::uint64_t seed, int epoch, long long iteration, torch::IntArrayRef shape, std::uint64_t salt) {
  const std::uint64_t stream = splitmix64(splitmix64(seed ^ salt) ^ (static_cast<std::uint64_t>(epoch) << 32) ^
                                          static_cast<std::uint64_t>(iteration));
  at::Generator generator = at::detail::createCPUGenerator(stream);
  return torch::randn(shape, generator, torch::TensorOptions().dtype(torch::kFloat));
}

}  // namespace ledvae
