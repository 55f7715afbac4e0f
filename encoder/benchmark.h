// Timings of the network on a prepared model directory (torch-free header): one training iteration
// (forward, both LE terms with their routing, backward, Adam step) and encode throughput excluding
// file parsing. Random initial weights: the cost does not depend on the values.
#pragma once
#include <filesystem>
#include <vector>

namespace ledvae {

struct NetworkTimings {
  std::vector<double> iteration_seconds;  // one per measured iteration (after warm-up)
  double encode_meshes_per_second = 0;
  int batch = 0, threads = 0, vertices = 0;
};

NetworkTimings benchmark_network(const std::filesystem::path& model_dir, int batch, int iterations, int threads,
                                 int encode_meshes);

}  // namespace ledvae
