// What a training iteration draws: a standardised batch from the coordinate cache, and seeded noise
// that is a function of (seed, epoch, iteration) alone, so that a resumed run draws what a straight one does.
#pragma once
#include <cstdint>
#include <vector>

#include <torch/torch.h>

#include "analysis/shape/coordinate_cache.h"

namespace ledvae {

// A standardised batch (B, N, 3) of subjects[first, first + count) from the memory-mapped cache.
torch::Tensor batch_tensor(const CoordinateCache& cache, const std::vector<long long>& subjects, size_t first,
                           size_t count, const torch::Tensor& mean, const torch::Tensor& std, const torch::Device& device);

// Standard normal noise of `shape` for (seed, epoch, iteration); `salt` separates the streams of one
// iteration (0: the code noise).
torch::Tensor iteration_noise(std::uint64_t seed, int epoch, long long iteration, torch::IntArrayRef shape, std::uint64_t salt = 0);

}  // namespace ledvae
