// `ledvae demo`: the whole chain on the built-in phantom with no input — phantom -> synthetic training
// population -> prepare -> a short LED-VAE training -> a two-group cohort with a known difference in
// the nose -> encode -> eigenprojection study -> latent traversals -> group comparison with effect
// maps -> one patient's profile -> report.html. Figures need an X display.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>

#include "analysis/core/progress.h"

namespace ledvae {

struct DemoOptions {
  std::filesystem::path out = "ledvae-demo";  // replaced on each run; refused if another program wrote it
  int subjects = 400;                         // training population
  int cohort = 160;                           // two-group cohort, half of them cases
  int vertices = 5000;                        // phantom vertex count
  std::uint64_t seed = 1;
  int epochs = 10;
  long permutations = 999;
  int threads = 0;                            // 0: all cores
  std::string command_line;
};

struct DemoResult {
  std::filesystem::path model, results, report;
  double seconds = 0;
};

// Prints numbered steps and their headline numbers through `progress`.
DemoResult run_demo(const DemoOptions& options, const Progress& progress);

}  // namespace ledvae
