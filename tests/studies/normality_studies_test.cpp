// `ledvae study normality` and `study eigenprojections`.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "analysis/csv.h"
#include "analysis/files.h"
#include "analysis/random.h"
#include "test_support.h"

namespace ledvae {
namespace {

using testing::run_ledvae;
using testing::ScratchDir;

TEST(NormalityStudy, RejectsTheMixtureBlockAndNotTheGaussianOne) {
  ScratchDir dir;
  {
    std::ofstream f(dir / "table.csv");
    f << "subject,label,gauss_1,gauss_2,mix_1,mix_2\n";
    Rng rng(8);
    for (int s = 0; s < 300; ++s) {
      const double g1 = rng.normal(), g2 = rng.normal(), m1 = rng.normal() + (s % 2 ? 3 : -3), m2 = rng.normal();
      f << "s" << s << ",x," << g1 << ',' << g2 << ',' << m1 << ',' << m2 << '\n';
    }
  }
  const auto r = run_ledvae("study normality --table " + (dir / "table.csv").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const CsvTable t = read_csv(dir / "out" / "results.csv");
  ASSERT_EQ(t.rows.size(), 4u);
  EXPECT_EQ(t.rows[2][t.column("column")], "mix_1");
  EXPECT_LT(t.number(2, t.column("shapiro_q")), 1e-6);
  EXPECT_GT(t.number(0, t.column("shapiro_q")), 0.05);
  const CsvTable b = read_csv(dir / "out" / "blocks.csv");
  ASSERT_EQ(b.rows.size(), 2u);
  EXPECT_GT(b.number(0, b.column("henze_zirkler_q")), 0.05);
  EXPECT_LT(b.number(1, b.column("henze_zirkler_q")), 1e-6);
  const auto summary = nlohmann::json::parse(read_file_bytes(dir / "out" / "summary.json"));
  EXPECT_EQ(summary["normality"]["skipped_columns"], nlohmann::json({"label"}));
  // --columns picks and names a missing one.
  const auto missing = run_ledvae("study normality --table " + (dir / "table.csv").string() + " --columns gauss_1,nope --out " +
                                  (dir / "out2").string());
  EXPECT_EQ(missing.exit_code, 3);
  EXPECT_NE(missing.output.find("nope"), std::string::npos) << missing.output;
}

// On the training split the standardised projections have mean 0 and sd 1 by construction (m* and s*
// are fitted on exactly those meshes): a property the study's values must show.
TEST(EigenprojectionStudy, TrainSplitValuesAreStandardisedAndEveryComponentIsTested) {
  ScratchDir dir;
  ASSERT_EQ(run_ledvae("phantom --vertices 5000 --out " + (dir / "ph").string()).exit_code, 0);
  const std::string tmpl = (dir / "ph" / "phantom.ply").string(), palette = (dir / "ph" / "palette.csv").string();
  ASSERT_EQ(run_ledvae("synth --template " + tmpl + " --palette " + palette + " --subjects 120 --seed 2 --out " + (dir / "pop").string()).exit_code, 0);
  ASSERT_EQ(run_ledvae("prepare --template " + tmpl + " --palette " + palette + " --eigen-k 30 --subjects " +
                       (dir / "pop" / "subjects.csv").string() + " --out " + (dir / "model").string()).exit_code, 0);
  const auto r = run_ledvae("study eigenprojections --model " + (dir / "model").string() + " --out " + (dir / "eig").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const CsvTable values = read_csv(dir / "eig" / "values.csv");
  const CsvTable results = read_csv(dir / "eig" / "results.csv");
  const CsvTable blocks = read_csv(dir / "eig" / "blocks.csv");
  EXPECT_EQ(values.header.size() - 1, results.rows.size());
  EXPECT_EQ(results.rows.size() % blocks.rows.size(), 0u);
  const int kappa = static_cast<int>(results.rows.size() / blocks.rows.size());
  EXPECT_EQ(kappa, 5);
  for (size_t c = 1; c < values.header.size(); ++c) {
    double sum = 0, sq = 0;
    for (size_t i = 0; i < values.rows.size(); ++i) sum += values.number(i, static_cast<int>(c));
    const double mean = sum / values.rows.size();
    for (size_t i = 0; i < values.rows.size(); ++i) sq += std::pow(values.number(i, static_cast<int>(c)) - mean, 2);
    EXPECT_NEAR(mean, 0.0, 1e-6) << values.header[c];
    EXPECT_NEAR(std::sqrt(sq / (values.rows.size() - 1)), 1.0, 1e-6) << values.header[c];
  }
  // The synthetic factors are Gaussian: few components reject at q < 0.05.
  int rejecting = 0;
  for (size_t i = 0; i < results.rows.size(); ++i) rejecting += results.number(i, results.column("shapiro_q")) < 0.05;
  EXPECT_LE(rejecting, static_cast<int>(results.rows.size()) / 4);
  EXPECT_EQ(results.rows[0][results.column("rank")], "1");
}

}  // namespace
}  // namespace ledvae
