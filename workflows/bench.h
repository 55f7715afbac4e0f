// `ledvae bench`: measured figures for the heavy steps. Timings are medians of `repeats` runs; prepare
// runs in a child process (this binary) so that its peak RSS is its own.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis/shape/template.h"
#include "encoder/train_world.h"

namespace ledvae {

struct BenchOptions {
  std::filesystem::path template_file;  // empty: only the association benchmark
  TemplateOptions template_options;
  int eigen_k = 50, kappa = 5;
  int subjects = 200;                    // synthetic subjects for prepare (0: skip it)
  int repeats = 3;
  std::filesystem::path work;            // scratch folder (empty: a temporary one, removed)
  int threads = 0;
  bool network = false;                  // also a training iteration and encoding
  int batch_size = 16, iterations = 10;
  // The architectures whose training iteration is timed (network); each is reported with its ratio to
  // the first's.
  std::vector<std::string> archs = {"led-vae"};
  std::vector<int> sampling = {4, 4, 4, 4};
  // Data-parallel (world.size > 1, network): every rank runs this benchmark, each on batch_size / size
  // meshes, with its gradients averaged; rank 0's lines add the all-reduce and a model of the scaling.
  TrainWorld world;
  long associate_variants = 0;           // 0: skip the association benchmark
  int associate_subjects = 2000, associate_regions = 12;
};

struct BenchResult {
  nlohmann::json figures;           // what --json writes
  std::vector<std::string> lines;   // one printed line per measurement
};

BenchResult run_bench(const BenchOptions& options);

}  // namespace ledvae
