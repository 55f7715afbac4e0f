// The suites' phantom fixture: the phantom head in dir/ph, a synthetic population of it, and the
// prepare options of a model of that population (the caller sets kappa, eigen_k, sampling, ...).
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>

#include "analysis/core/parallel.h"
#include "analysis/shape/template.h"
#include "analysis/synthetic/phantom.h"
#include "analysis/synthetic/synthetic_population.h"
#include "workflows/populations.h"
#include "workflows/prepare.h"

namespace ledvae::testing {

struct PhantomPopulation {
  std::filesystem::path template_file;  // dir/ph/phantom.ply
  TemplateOptions palette;              // dir/ph/palette.csv
  std::filesystem::path population;     // its folder (subjects.csv, meshes/)
  Template loaded() const { return load_template(template_file, palette); }
};

// Writes the phantom of about `vertices` vertices and `population` of it in dir/<folder>.
PhantomPopulation write_phantom_population(const std::filesystem::path& dir, int vertices, const SynthOptions& population,
                                           const std::string& folder = "pop", int threads = 2);

// PrepareOptions of the population's subjects on the phantom template, written to `out` (replaced).
PrepareOptions phantom_prepare_options(const PhantomPopulation& p, const std::filesystem::path& out);

// The population the encoder suites use: `subjects` subjects, 3 factors per region, the given seed.
SynthOptions phantom_population(int subjects, std::uint64_t seed = 1);

// The encoder suites' prepared, untrained model in dir/model: the phantom (1,352 vertices, 11 regions),
// `population` in dir/pop, two hierarchy levels, kappa 3, eigen_k 3, split 80/10/10 by index (subject
// i mod 100: the first 10 test, the next 10 validation, the rest training). Returns dir/model.
std::filesystem::path prepare_phantom_model(const std::filesystem::path& dir, const SynthOptions& population);

}  // namespace ledvae::testing
