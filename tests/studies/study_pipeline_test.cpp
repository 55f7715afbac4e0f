// End to end on the phantom: synth -> prepare -> train a LED-VAE -> encode cohorts -> study compare /
// profile. The cohorts have a known shift in one region's true factors (nose, factor 1, +1.5 sd for the
// cases); the second also has a confounder (age, older cases, acting on the forehead).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "analysis/csv.h"
#include "analysis/files.h"
#include "test_support.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::run_ledvae;

class StudyPipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new testing::ScratchDir();
    const fs::path d = root_->path();
    const std::string tmpl = (d / "ph" / "phantom.ply").string(), palette = (d / "ph" / "palette.csv").string();
    const std::string synth = "synth --template " + tmpl + " --palette " + palette;
    for (const std::string& command :
         {"phantom --out " + (d / "ph").string(), synth + " --subjects 400 --seed 1 --out " + (d / "train").string(),
          synth + " --subjects 160 --seed 22 --shift nose:1:1.5 --out " + (d / "plain").string(),
          synth + " --subjects 160 --seed 23 --shift nose:1:1.5 --age-effect forehead:1:1.5 --age-case-shift 0.5 --out " +
              (d / "confounded").string(),
          synth + " --subjects 1 --seed 5 --shift nose:1:6 --out " + (d / "patient").string(),
          "prepare --template " + tmpl + " --palette " + palette + " --eigen-k 30 --subjects " + (d / "train" / "subjects.csv").string() +
              " --out " + (d / "model").string(),
          "train --model " + (d / "model").string() + " --epochs 10 --batch-size 8 --lr 1e-3 --alpha 1",
          "encode --model " + (d / "model").string() + " --subjects " + (d / "plain" / "subjects.csv").string() + " --out " +
              (d / "plain.csv").string(),
          "encode --model " + (d / "model").string() + " --subjects " + (d / "confounded" / "subjects.csv").string() + " --out " +
              (d / "confounded.csv").string()}) {
      const auto r = run_ledvae(command);
      ASSERT_EQ(r.exit_code, 0) << command << "\n" << r.output;
    }
  }
  static void TearDownTestSuite() {
    delete root_;
    root_ = nullptr;
  }
  static fs::path dir() { return root_->path(); }

  static std::string compare(const std::string& cohort, const std::string& out, const std::string& extra = "") {
    return "study compare --codes " + (dir() / (cohort + ".csv")).string() + " --subjects " + (dir() / cohort / "subjects.csv").string() +
           " --group group --reference control --permutations 999 --out " + (dir() / out).string() + " " + extra;
  }

  // The shifted region (nose) has q < 0.01 and at least 90 % of the others q > 0.05.
  static void expect_only_nose(const CsvTable& t) {
    int others = 0, quiet = 0;
    for (size_t r = 0; r < t.rows.size(); ++r) {
      const double q = t.number(r, t.column("q"));
      if (t.rows[r][0] == "nose") {
        EXPECT_LT(q, 0.01);
        EXPECT_LT(t.number(r, t.column("permutation_p")), 0.01);
      } else {
        ++others;
        quiet += q > 0.05;
      }
    }
    EXPECT_EQ(others, 11);
    EXPECT_GE(quiet, 0.9 * others) << quiet << " of " << others << " other regions have q > 0.05";
  }

  static testing::ScratchDir* root_;
};
testing::ScratchDir* StudyPipeline::root_ = nullptr;

// One test (ctest runs every test in its own process, so a fixture would train once per test).
TEST_F(StudyPipeline, CompareCovariatesAndProfileOnATrainedPhantomModel) {
  SCOPED_TRACE("compare finds the shifted region and maps its effect");
  {
    const auto r = run_ledvae(compare("plain", "cmp", "--model " + (dir() / "model").string()));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    expect_only_nose(read_csv(dir() / "cmp" / "results.csv"));
    // The decoded group difference, region by region: the nose moves most, and outwards (+delta).
    const auto summary = nlohmann::json::parse(read_file_bytes(dir() / "cmp" / "summary.json"));
    const auto& peaks = summary["effect_maps"]["case"]["peak_in_region_displacement"];
    std::string largest;
    double best = -1;
    for (auto it = peaks.begin(); it != peaks.end(); ++it)
      if (it.value().get<double>() > best) {
        best = it.value().get<double>();
        largest = it.key();
      }
    EXPECT_EQ(largest, "nose");
    const CsvTable map = read_csv(dir() / "cmp" / "effect_case.csv");
    EXPECT_EQ(map.rows.size(), 5048u);
    ASSERT_TRUE(fs::exists(dir() / "cmp" / "effect_case.ply"));
  }
  SCOPED_TRACE("covariates remove the confounded region");
  {
    const auto without = run_ledvae(compare("confounded", "raw"));
    ASSERT_EQ(without.exit_code, 0) << without.output;
    const CsvTable raw = read_csv(dir() / "raw" / "results.csv");
    const auto with = run_ledvae(compare("confounded", "adjusted", "--covariates age"));
    ASSERT_EQ(with.exit_code, 0) << with.output;
    const CsvTable adjusted = read_csv(dir() / "adjusted" / "results.csv");
    expect_only_nose(adjusted);
    EXPECT_EQ(adjusted.rows[0][adjusted.column("test")], "mancova-pillai");
    for (size_t r = 0; r < raw.rows.size(); ++r)
      if (raw.rows[r][0] == "forehead") {
        EXPECT_LT(raw.number(r, raw.column("q")), 0.05) << "the age confounder should show without adjustment";
        EXPECT_GT(adjusted.number(r, adjusted.column("q")), 0.05);
      }
  }
  SCOPED_TRACE("profile flags the deviating region");
  const std::string base = "study profile --model " + (dir() / "model").string() + " --reference " + (dir() / "plain.csv").string() +
                           " --reference-subjects " + (dir() / "plain" / "subjects.csv").string();
  const auto r = run_ledvae(base + " --match group=control --scan " + (dir() / "patient" / "meshes" / "subject_00000.ply").string() +
                            " --align rigid --out " + (dir() / "profile").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const CsvTable t = read_csv(dir() / "profile" / "results.csv");
  ASSERT_EQ(t.rows.size(), 12u);
  size_t worst = 0;
  for (size_t i = 0; i < t.rows.size(); ++i)
    if (t.number(i, t.column("mahalanobis")) > t.number(worst, t.column("mahalanobis"))) worst = i;
  EXPECT_EQ(t.rows[worst][0], "nose");
  EXPECT_GT(t.number(worst, t.column("chi2_percentile")), 99.0);
  EXPECT_EQ(t.rows[worst][t.column("flag")], "above_99th");
  EXPECT_EQ(read_csv(dir() / "profile" / "latents.csv").rows.size(), 60u);
  EXPECT_TRUE(fs::exists(dir() / "profile" / "displacement.ply"));
  const auto none = run_ledvae(base + " --match group=nobody --scan " + (dir() / "patient" / "meshes" / "subject_00000.ply").string() +
                               " --out " + (dir() / "profile2").string());
  EXPECT_EQ(none.exit_code, 3);
  EXPECT_NE(none.output.find("0 reference subject(s) match group=nobody"), std::string::npos) << none.output;
  EXPECT_FALSE(fs::exists(dir() / "profile2"));
}

}  // namespace
}  // namespace ledvae
