#include "workflows/generate.h"

#include <algorithm>
#include <cstdio>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/random.h"
#include "analysis/io/codes.h"
#include "analysis/io/mesh_io.h"
#include "encoder/trained_model.h"

namespace ledvae {

namespace {

struct NamedCodes {
  Eigen::MatrixXd z;
  std::vector<std::string> names;
};

NamedCodes named_random_codes(const GenerateOptions& o, int latent) {
  NamedCodes c;
  c.z = random_codes(o.random, latent, o.truncation, o.seed);
  for (int s = 0; s < o.random; ++s) {
    char name[32];
    std::snprintf(name, sizeof name, "random_%05d", s);
    c.names.push_back(name);
  }
  return c;
}

NamedCodes traversal_codes(const GenerateOptions& o, const TrainedModel& model) {
  const auto& regions = model.region_names();
  const int kappa = model.kappa();
  const auto it = std::find(regions.begin(), regions.end(), o.region);
  if (it == regions.end()) throw UsageError("--traverse: no region '" + o.region + "'");
  const int r = static_cast<int>(it - regions.begin());
  if (o.latent < 0 || o.latent > kappa) throw UsageError("--traverse: k must be between 1 and " + std::to_string(kappa));
  if (o.steps < 2) throw UsageError("--steps must be at least 2");
  std::vector<int> latents;
  for (int k = 1; k <= kappa; ++k)
    if (o.latent == 0 || o.latent == k) latents.push_back(r * kappa + k - 1);
  NamedCodes c;
  c.z = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(latents.size()) * o.steps, model.latent_size());
  for (size_t l = 0; l < latents.size(); ++l)
    for (int s = 0; s < o.steps; ++s) {
      c.z(static_cast<Eigen::Index>(l) * o.steps + s, latents[l]) = o.lo + (o.hi - o.lo) * s / (o.steps - 1);
      c.names.push_back("traverse_" + o.region + "_" + std::to_string(latents[l] - r * kappa + 1) + "_" + std::to_string(s));
    }
  return c;
}

}  // namespace

Eigen::MatrixXd random_codes(int count, int latent, double truncation, std::uint64_t seed) {
  if (count < 1 || !(truncation > 0)) throw UsageError("--random must be at least 1 and --truncation positive");
  Eigen::MatrixXd z(count, latent);
  for (int s = 0; s < count; ++s) {
    Rng rng = Rng::stream(seed, static_cast<std::uint64_t>(s));
    for (int j = 0; j < latent; ++j) z(s, j) = truncation * rng.normal();
  }
  return z;
}

GenerateResult run_generate(const GenerateOptions& o) {
  const auto model = TrainedModel::load(o.model_dir, o.device);
  NamedCodes codes;
  if (o.mode == GenerateMode::Random) {
    codes = named_random_codes(o, model->latent_size());
  } else if (o.mode == GenerateMode::Codes) {
    const Codes c = read_codes_csv(o.codes, model->region_names(), model->kappa());
    codes = {c.mu, c.subjects};
  } else {
    codes = traversal_codes(o, *model);
  }
  const std::vector<Vertices> meshes = model->generate(codes.z);
  StagedDirectory staged(o.out, o.force);
  GenerateResult result;
  for (size_t m = 0; m < meshes.size(); ++m) {
    Mesh mesh;
    mesh.V = meshes[m];
    mesh.F = model->template_mesh().F;
    if (o.colour) mesh.C = model->template_mesh().C;
    std::string file = codes.names[m];
    std::replace(file.begin(), file.end(), '/', '_');
    std::replace(file.begin(), file.end(), '\\', '_');
    write_ply(staged.path() / (file + ".ply"), mesh);
    result.names.push_back(file);
  }
  staged.commit();
  return result;
}

}  // namespace ledvae
