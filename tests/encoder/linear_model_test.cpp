// The linear baselines through the product: `train --arch pca | pca-bundle`, then TrainedModel, the CLI
// and a study use them like any trained model.
#include <fstream>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "analysis/io/csv.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/model_directory.h"
#include "phantom_model.h"
#include "encoder/trained_model.h"
#include "studies/traversal_study.h"
#include "test_support.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::run_ledvae;

// Phantom, 40 subjects (20 for training) without a size factor and with kappa = 3 factors per region: the training shapes
// have rank at most 3 per region and at most the latent size overall, so both linear models are exact.
class LinearModels : public ::testing::Test {
 protected:
  void SetUp() override {
    SynthOptions population;
    population.subjects = 40;  // 20 train, 10 val, 10 test
    population.seed = 4;
    population.factors_per_region = 3;
    population.size_std = 0;
    testing::prepare_phantom_model(dir_.path(), population);
  }
  fs::path trained(const std::string& arch) {
    const fs::path copy = dir_.path() / arch;
    fs::copy(dir_.path() / "model", copy, fs::copy_options::recursive);
    const auto r = run_ledvae("train --model " + copy.string() + " --arch " + arch);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return copy;
  }
  // The training meshes as the model saw them (the coordinate cache).
  std::vector<Vertices> training_meshes(const fs::path& model) const {
    const ModelDirectory dir(model);
    const CoordinateCache cache(dir.coordinates_file());
    std::vector<Vertices> meshes;
    for (long long row : dir.split("train").cache_rows) meshes.push_back(cache.subject(row));
    return meshes;
  }
  testing::ScratchDir dir_;
};

double largest_difference(const std::vector<Vertices>& a, const std::vector<Vertices>& b, const std::vector<int>* only = nullptr) {
  double worst = 0;
  for (size_t m = 0; m < a.size(); ++m) {
    if (!only) {
      worst = std::max(worst, (a[m] - b[m]).cwiseAbs().maxCoeff());
      continue;
    }
    for (int v : *only) worst = std::max(worst, (a[m].row(v) - b[m].row(v)).cwiseAbs().maxCoeff());
  }
  return worst;
}

TEST_F(LinearModels, PcaReconstructsTheTrainingMeshesExactlyAndWorksAsAModel) {
  const fs::path model = trained("pca");
  const nlohmann::json training = ModelDirectory(model).read_manifest().at("training");
  EXPECT_EQ(training.at("arch"), "pca");
  EXPECT_EQ(training.at("weights"), "linear_model");
  EXPECT_EQ(read_csv(ModelDirectory(model).train_log_file()).rows.size(), 1u);
  const auto loaded = TrainedModel::load(model);
  EXPECT_EQ(loaded->arch(), "pca");
  EXPECT_FALSE(loaded->has_sigma());
  const std::vector<Vertices> meshes = training_meshes(model);
  ASSERT_LE(static_cast<int>(meshes.size()), loaded->latent_size() + 1);  // all components span the training set
  const std::vector<Vertices> rebuilt = loaded->generate(loaded->encode(meshes));
  const double size = meshes[0].cwiseAbs().maxCoeff();
  EXPECT_LT(largest_difference(rebuilt, meshes), 1e-9 * size);  // the cache's float32 values, reproduced in double

  // The CLI: codes of scans, and meshes from codes.
  const fs::path codes = dir_.path() / "pca_codes.csv";
  const auto e = run_ledvae("encode --model " + model.string() + " --codes mu --subjects " + (dir_.path() / "pop" / "subjects.csv").string() +
                            " --out " + codes.string());
  ASSERT_EQ(e.exit_code, 0) << e.output;
  const auto g = run_ledvae("generate --model " + model.string() + " --codes " + codes.string() + " --out " + (dir_.path() / "gen").string());
  EXPECT_EQ(g.exit_code, 0) << g.output;
  EXPECT_EQ(run_ledvae("train --model " + model.string() + " --arch pca --eta1 1").exit_code, 2);

  // More components than the training set's rank: the codes past it are constant, and the evaluation against the
  // true factors takes the canonical correlations of the varying ones (it refused a constant column before).
  const fs::path scores = dir_.path() / "pca_evaluate.json";
  const auto v = run_ledvae("evaluate --model " + model.string() + " --factors " + (dir_.path() / "pop" / "factors.csv").string() +
                            " --json " + scores.string());
  ASSERT_EQ(v.exit_code, 0) << v.output;
  std::ifstream in(scores);
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_FALSE(j.at("factors").empty());
  for (const auto& region : j.at("factors")) {
    const double cca = region.at("cca_own").get<double>();
    EXPECT_TRUE(cca >= 0 && cca <= 1 + 1e-12) << region.dump();
  }
}

TEST_F(LinearModels, TheBundleReconstructsEveryRegionAndItsLatentsMoveTheirRegionOnly) {
  const fs::path model = trained("pca-bundle");
  const auto loaded = TrainedModel::load(model);
  EXPECT_EQ(loaded->arch(), "pca-bundle");
  const std::vector<Vertices> meshes = training_meshes(model);
  const std::vector<Vertices> rebuilt = loaded->generate(loaded->encode(meshes));
  const double size = meshes[0].cwiseAbs().maxCoeff();
  // Exact to float precision: the cache's float32 rounding lifts each region's rank-3 variation off its
  // 3 components by ~1e-7 of the coordinates.
  for (const std::vector<int>& region : loaded->region_vertices()) EXPECT_LT(largest_difference(rebuilt, meshes, &region), 1e-6 * size);

  TraversalOptions t;
  t.model_dir = model;
  t.out = dir_.path() / "trav";
  t.figure_size = 64;
  const TraversalResult r = run_traversals(t);
  for (const LatentTraversal& l : r.latents) EXPECT_DOUBLE_EQ(l.in_region_share, 1.0) << l.latent;
}

}  // namespace
}  // namespace ledvae
