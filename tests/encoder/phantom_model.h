// A prepared, untrained phantom model directory for the encoder suites: phantom (1,352 vertices, 11
// regions), the given synthetic population, two hierarchy levels, kappa 3, split 80/10/10 by index
// (subject i mod 100: the first 10 test, the next 10 validation, the rest training).
#pragma once
#include <filesystem>

#include "analysis/core/parallel.h"
#include "analysis/synthetic/phantom.h"
#include "analysis/synthetic/synthetic_population.h"
#include "workflows/populations.h"
#include "workflows/prepare.h"

namespace ledvae::testing {

// The population most suites use: `subjects` subjects, kappa = 3 factors per region, the given seed.
inline SynthOptions phantom_population(int subjects, std::uint64_t seed = 1) {
  SynthOptions o;
  o.subjects = subjects;
  o.seed = seed;
  o.factors_per_region = 3;
  return o;
}

inline std::filesystem::path prepare_phantom_model(const std::filesystem::path& dir, const SynthOptions& population) {
  const std::filesystem::path ph = dir / "ph", pop = dir / "pop";
  write_phantom(ph, 1300, false);
  TemplateOptions palette;
  palette.palette = ph / "palette.csv";
  write_synthetic_population(load_template(ph / "phantom.ply", palette), population, pop, false, hardware_threads());
  PrepareOptions p;
  p.template_file = ph / "phantom.ply";
  p.template_options = palette;
  p.subjects_csv = pop / "subjects.csv";
  p.selection.kappa = 3;
  p.eigen_k = 3;
  p.sampling = {4, 4};
  p.split = parse_split("80/10/10");
  p.out = dir / "model";
  prepare_model(p);
  return p.out;
}

}  // namespace ledvae::testing
