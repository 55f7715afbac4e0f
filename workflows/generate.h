// `ledvae generate`: meshes decoded from codes: random codes z ~ N(0, t^2 I), the codes of a codes
// CSV, or a traversal of one latent (or all of a region's) from the zero code.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>
#include "encoder/runtime.h"

namespace ledvae {

enum class GenerateMode { Random, Codes, Traverse };

struct GenerateOptions {
  std::filesystem::path model_dir;
  std::filesystem::path out;         // folder of <name>.ply
  GenerateMode mode = GenerateMode::Random;
  int random = 16;                   // Random: how many
  double truncation = 0.8;           // Random: t
  std::uint64_t seed = 1;
  std::filesystem::path codes;       // Codes: the CSV
  std::string region;                // Traverse: the region's name
  int latent = 0;                    // Traverse: k (1-based); 0 = every latent of the region
  double lo = -3, hi = 3;            // Traverse: range
  int steps = 7;
  bool colour = false;               // write the template's region colours
  bool force = false;
  Device device = Device::Cpu;
};

struct GenerateResult {
  std::vector<std::string> names;    // file stems, in order
};

// UsageError for impossible options (an unknown region, k out of range, fewer than 2 steps).
GenerateResult run_generate(const GenerateOptions& options);

// The codes of --random: row s is truncation * N(0, I), drawn from the seed's stream s (Rng::stream(seed, s)),
// so that any one row is the same whatever the count. UsageError unless count >= 1 and truncation > 0.
Eigen::MatrixXd random_codes(int count, int latent, double truncation, std::uint64_t seed);

}  // namespace ledvae
