// `ledvae study signed-distance` on a population whose factors also move tangentially.
#include "studies/signed_distance_study.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "analysis/core/files.h"
#include "analysis/io/csv.h"
#include "analysis/shape/model_directory.h"
#include "test_support.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::run_ledvae;
using testing::ScratchDir;

class SignedDistanceStudyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(run_ledvae("phantom --vertices 5000 --out " + (dir / "ph").string()).exit_code, 0);
    ASSERT_EQ(run_ledvae("synth " + tmpl() + " --subjects 300 --seed 4 --factors-per-region 3 --tangential 2 --out " +
                         (dir / "pop").string()).exit_code, 0);
  }
  std::string tmpl() const {
    return "--template " + (dir / "ph" / "phantom.ply").string() + " --palette " + (dir / "ph" / "palette.csv").string();
  }
  fs::path prepare(const std::string& variant, const std::string& extra) {
    const fs::path out = dir / ("model-" + variant);
    const auto r = run_ledvae("prepare " + tmpl() + " --eigen-k 20 --signed-distance " + variant + " --subjects " +
                              (dir / "pop" / "subjects.csv").string() + extra + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return out;
  }
  ScratchDir dir;
};

// The noise term of a linear field's component is u^T e with u a unit vector and e ~ N(0, s^2) per
// vertex: N(0, s^2), so E|dz| = sqrt(2 / pi) s / (the component's training std). The paper's field
// folds the tangential motion into its magnitude and rejects normality far more often.
TEST_F(SignedDistanceStudyTest, RetestShiftMatchesTheNoiseAndTheNormFieldIsTheLeastNormal) {
  const fs::path normal_model = prepare("normal", " --mm-per-unit 10");
  const double noise_mm = 0.5, noise_units = noise_mm / 10;
  SignedDistanceStudyOptions o;
  o.model_dir = normal_model;
  o.noise_mm = noise_mm;
  o.out = dir / "study";
  const SignedDistanceStudyResult r = run_signed_distance_study(o, Progress(false));
  ASSERT_EQ(r.summary.variants.size(), 3u);
  EXPECT_EQ(r.summary.mm_per_unit, 10);
  EXPECT_DOUBLE_EQ(r.summary.noise_units, noise_units);
  const VariantMeasures &norm = r.summary.variants[0], &normal = r.summary.variants[1];
  EXPECT_EQ(norm.variant, "norm");
  EXPECT_GT(norm.shapiro_rejections, 2 * normal.shapiro_rejections + 3);
  EXPECT_GT(norm.retest_mean_sd, normal.retest_mean_sd);

  const PreparedModel m = read_prepared_model(ModelDirectory(normal_model));
  const CsvTable components = read_csv(dir / "study" / "components.csv");
  double ratio = 0;
  int count = 0;
  for (size_t i = 0; i < components.rows.size(); ++i) {
    if (components.rows[i][components.column("variant")] != "normal") continue;
    const int c = count++;
    const double scale = m.local_bases[static_cast<size_t>(c / 5)].scale[c % 5];
    ratio += components.number(i, components.column("retest_mean_sd")) * scale / noise_units;
  }
  ASSERT_EQ(count, 60);
  EXPECT_NEAR(ratio / count, std::sqrt(2 / M_PI), 0.06);

  const auto summary = nlohmann::json::parse(read_file_bytes(dir / "study" / "summary.json"));
  EXPECT_EQ(summary, nlohmann::json(r.summary));
  EXPECT_EQ(nlohmann::json(summary.get<SignedDistanceSummary>()), summary);
  EXPECT_EQ(read_csv(dir / "study" / "results.csv").rows.size(), 3u);
}

TEST_F(SignedDistanceStudyTest, AModelWithoutAUnitNeedsMmPerUnit) {
  const fs::path model = prepare("xyz", "");
  const auto r = run_ledvae("study signed-distance --model " + model.string() + " --out " + (dir / "s").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("give --mm-per-unit"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "s"));
  const auto ok = run_ledvae("study signed-distance --model " + model.string() + " --variants xyz --mm-per-unit 1 --out " +
                             (dir / "s").string());
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("xyz"), std::string::npos) << ok.output;
  EXPECT_EQ(run_ledvae("study signed-distance --model " + model.string() + " --variants tangent --mm-per-unit 1 --out " +
                       (dir / "t").string()).exit_code, 2);
}

}  // namespace
}  // namespace ledvae
