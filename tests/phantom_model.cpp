#include "phantom_model.h"

#include "analysis/core/parallel.h"
#include "analysis/shape/dataset.h"

namespace ledvae::testing {

namespace fs = std::filesystem;

PhantomPopulation write_phantom_population(const fs::path& dir, int vertices, const SynthOptions& population, const std::string& folder,
                                           int threads) {
  PhantomPopulation p;
  write_phantom(dir / "ph", vertices, true);
  p.template_file = dir / "ph" / "phantom.ply";
  p.palette.palette = dir / "ph" / "palette.csv";
  p.population = dir / folder;
  write_synthetic_population(p.loaded(), population, p.population, true, threads);
  return p;
}

PrepareOptions phantom_prepare_options(const PhantomPopulation& p, const fs::path& out) {
  PrepareOptions o;
  o.template_file = p.template_file;
  o.template_options = p.palette;
  o.subjects_csv = p.population / "subjects.csv";
  o.out = out;
  o.force = true;
  return o;
}

SynthOptions phantom_population(int subjects, std::uint64_t seed) {
  SynthOptions o;
  o.subjects = subjects;
  o.seed = seed;
  o.factors_per_region = 3;
  return o;
}

fs::path prepare_phantom_model(const fs::path& dir, const SynthOptions& population) {
  PrepareOptions p = phantom_prepare_options(write_phantom_population(dir, 1300, population, "pop", hardware_threads()), dir / "model");
  p.selection.kappa = 3;
  p.eigen_k = 3;
  p.sampling = {4, 4};
  p.split = parse_split("80/10/10");
  prepare_model(p);
  return p.out;
}

}  // namespace ledvae::testing
