#include "encoder/variation_predictability.h"

#include <gtest/gtest.h>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"
#include "analysis/shape/regions.h"
#include "analysis/shape/template.h"
#include "encoder/model_config.h"
#include "phantom_model.h"
#include "test_support.h"
#include "workflows/populations.h"
#include "workflows/prepare.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;

// A prepared phantom model (spirals, pooling, standardisation) for the classifier; no training.
class VpModel : public ::testing::Test {
 protected:
  // Built once per process in SetUp (not SetUpTestSuite, whose failures ctest reports as skips).
  void SetUp() override {
    if (!dir_) build();
    ASSERT_TRUE(prepared_) << "the suite's prepared model could not be built (see the first failure)";
  }
  static void build() {
    dir_ = new testing::ScratchDir();
    SynthOptions population;
    population.subjects = 20;
    population.seed = 3;
    population.factors_per_region = 2;
    PrepareOptions p = testing::phantom_prepare_options(testing::write_phantom_population(dir_->path(), 1300, population),
                                                        dir_->path() / "model");
    p.selection.kappa = 2;
    p.eigen_k = 3;
    p.sampling = {4, 4};
    prepare_model(p);
    prepared_ = new PreparedModel(read_prepared_model(ModelDirectory(p.out)));
  }
  static void TearDownTestSuite() {
    delete prepared_;
    delete dir_;
  }
  static const PreparedModel& prepared() { return *prepared_; }
  // A linear generator G(z) = mean + sum_k z_k B_k with B_k random on the vertices of region
  // own_region(k) only (everywhere for -1), or one field B for every latent.
  static CodeGenerator linear_generator(bool each_its_region, int latents, int kappa) {
    const PreparedModel& m = prepared();
    std::vector<Vertices> fields;
    Rng rng(5);
    Vertices shared = Vertices::Zero(m.mean.rows(), 3);
    for (Eigen::Index i = 0; i < shared.size(); ++i) shared.data()[i] = rng.normal();
    for (int k = 0; k < latents; ++k) {
      Vertices b = Vertices::Zero(m.mean.rows(), 3);
      for (int v : m.local_bases.at(static_cast<size_t>(k / kappa)).vertices)
        for (int a = 0; a < 3; ++a) b(v, a) = rng.normal();
      fields.push_back(each_its_region ? b : shared);
    }
    return [fields, &m](const Eigen::MatrixXd& z) {
      std::vector<Vertices> out;
      for (Eigen::Index s = 0; s < z.rows(); ++s) {
        Vertices v = m.mean;
        for (size_t k = 0; k < fields.size(); ++k) v += z(s, static_cast<Eigen::Index>(k)) * fields[k].cwiseProduct(m.std);
        out.push_back(v);
      }
      return out;
    };
  }
  static std::vector<int> channels() { return std::vector<int>(prepared().spirals.size(), 16); }
  static testing::ScratchDir* dir_;
  static PreparedModel* prepared_;
};
testing::ScratchDir* VpModel::dir_ = nullptr;
PreparedModel* VpModel::prepared_ = nullptr;

VpOptions short_protocol() {
  VpOptions o;
  o.pairs = 3000;
  o.train_share = 0.5;
  o.epochs = 20;
  o.learning_rate = 1e-3;
  o.splits = 1;
  o.threads = 2;
  o.progress = false;
  return o;
}

TEST_F(VpModel, LatentsThatEachMoveTheirOwnRegionArePredicted) {
  const int kappa = 2, latents = kappa * static_cast<int>(prepared().region_names.size());
  const VpResult r = variation_predictability(prepared(), channels(), latents, linear_generator(true, latents, kappa), short_protocol());
  EXPECT_EQ(r.latents, latents);
  EXPECT_EQ(r.train_pairs, 1500);
  EXPECT_GE(r.accuracy, 0.95) << "chance " << r.chance;
}

TEST_F(VpModel, LatentsThatAllMoveTheSameFieldAreNotPredicted) {
  const int kappa = 2, latents = kappa * static_cast<int>(prepared().region_names.size());
  const VpResult r = variation_predictability(prepared(), channels(), latents, linear_generator(false, latents, kappa), short_protocol());
  // Every pair differs by a multiple of one field: no input says which latent changed.
  EXPECT_LT(r.accuracy, 3 * r.chance) << "chance " << r.chance;
}

TEST_F(VpModel, TheCodeProtocolAndBadOptions) {
  const VpOptions code = VpOptions::code_protocol();
  EXPECT_EQ(code.epochs, 100);
  EXPECT_DOUBLE_EQ(code.train_share, 0.01);
  EXPECT_TRUE(code.best_of_evaluated_epochs);
  VpOptions o = short_protocol();
  o.train_share = 0.001;  // 2 training pairs: no batch of 32
  // The latents of the model's own regions (11 at 1,352 vertices: the phantom's chin is left out). A fixed
  // 24 (12 regions x 2) read past the last region's vertices: the test's occasional segfault.
  const int latents = 2 * static_cast<int>(prepared().region_names.size());
  EXPECT_THROW(variation_predictability(prepared(), channels(), latents, linear_generator(true, latents, 2), o), UsageError);
}

}  // namespace
}  // namespace ledvae
