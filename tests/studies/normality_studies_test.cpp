// `ledvae study normality` and `study eigenprojections`: the numbers through the run functions, the
// exit codes and messages through the binary.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/random.h"
#include "analysis/io/csv.h"
#include "studies/normality_studies.h"
#include "test_support.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::run_ledvae;
using testing::ScratchDir;

// 300 rows: a Gaussian block gauss_1, gauss_2 and a block whose first column is a two-component mixture.
void write_mixture_table(const fs::path& file) {
  std::ofstream f(file);
  f << "subject,label,gauss_1,gauss_2,mix_1,mix_2\n";
  Rng rng(8);
  for (int s = 0; s < 300; ++s) {
    const double g1 = rng.normal(), g2 = rng.normal(), m1 = rng.normal() + (s % 2 ? 3 : -3), m2 = rng.normal();
    f << "s" << s << ",x," << g1 << ',' << g2 << ',' << m1 << ',' << m2 << '\n';
  }
}

void expect_same_summary(const NormalitySummary& a, const NormalitySummary& b) {
  EXPECT_EQ(a.header.study, b.header.study);
  EXPECT_EQ(a.header.program, b.header.program);
  EXPECT_EQ(a.header.command_line, b.header.command_line);
  EXPECT_EQ(a.header.figures.files, b.header.figures.files);
  EXPECT_EQ(a.header.figures.skipped, b.header.figures.skipped);
  EXPECT_EQ(a.model, b.model);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.split, b.split);
  EXPECT_EQ(a.table, b.table);
  const NormalityCounts &m = a.normality, &n = b.normality;
  EXPECT_EQ(m.rows, n.rows);
  EXPECT_EQ(m.columns, n.columns);
  EXPECT_EQ(m.adjustment, n.adjustment);
  EXPECT_EQ(m.q_threshold, n.q_threshold);
  EXPECT_EQ(m.columns_rejecting.shapiro_wilk, n.columns_rejecting.shapiro_wilk);
  EXPECT_EQ(m.columns_rejecting.anderson_darling, n.columns_rejecting.anderson_darling);
  EXPECT_EQ(m.columns_rejecting.dagostino_pearson, n.columns_rejecting.dagostino_pearson);
  EXPECT_EQ(m.columns_rejecting.lilliefors, n.columns_rejecting.lilliefors);
  EXPECT_EQ(m.columns_rejecting.any, n.columns_rejecting.any);
  EXPECT_EQ(m.blocks_tested, n.blocks_tested);
  EXPECT_EQ(m.blocks_rejecting.mardia, n.blocks_rejecting.mardia);
  EXPECT_EQ(m.blocks_rejecting.henze_zirkler, n.blocks_rejecting.henze_zirkler);
  EXPECT_EQ(m.blocks_rejecting_names, n.blocks_rejecting_names);
  EXPECT_EQ(m.largest_ks_column, n.largest_ks_column);
  EXPECT_EQ(m.largest_ks_distance, n.largest_ks_distance);
  EXPECT_EQ(m.skipped_columns, n.skipped_columns);
}

TEST(NormalityStudy, RejectsTheMixtureBlockAndNotTheGaussianOne) {
  ScratchDir dir;
  write_mixture_table(dir / "table.csv");
  NormalityOptions o;
  o.table = dir / "table.csv";
  o.out = dir / "out";
  const NormalityStudyResult r = run_normality_study(o);
  ASSERT_EQ(r.folder, dir / "out");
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
  // The typed summary is what summary.json holds, and reads back field by field.
  EXPECT_EQ(nlohmann::json(r.summary), summary);
  EXPECT_EQ(r.summary.normality.blocks_rejecting_names, std::vector<std::string>({"mix"}));
  expect_same_summary(summary.get<NormalitySummary>(), r.summary);
}

TEST(NormalityStudy, CommandNamesAMissingColumnAndPrintsTheHeadline) {
  ScratchDir dir;
  write_mixture_table(dir / "table.csv");
  // --columns picks and names a missing one.
  const auto missing = run_ledvae("study normality --table " + (dir / "table.csv").string() + " --columns gauss_1,nope --out " +
                                  (dir / "out2").string());
  EXPECT_EQ(missing.exit_code, 3);
  EXPECT_NE(missing.output.find("nope"), std::string::npos) << missing.output;
  const auto ok = run_ledvae("study normality --table " + (dir / "table.csv").string() + " --columns gauss_1,gauss_2 --out " +
                             (dir / "out").string());
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("2 columns x 300 rows; rejecting normality at q < 0.05"), std::string::npos) << ok.output;
  EXPECT_NE(ok.output.find("results: " + (dir / "out").string()), std::string::npos) << ok.output;
  const auto bad = run_ledvae("study normality --table " + (dir / "table.csv").string() + " --adjust nope --out " +
                              (dir / "out3").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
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
  EigenprojectionOptions o;
  o.model_dir = dir / "model";
  o.out = dir / "eig";
  const NormalityStudyResult r = run_eigenprojection_study(o, Progress(false));
  ASSERT_EQ(r.folder, dir / "eig");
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
  // summary.json: the typed summary, with the model's own training split as the source.
  const auto summary = nlohmann::json::parse(read_file_bytes(dir / "eig" / "summary.json"));
  EXPECT_EQ(nlohmann::json(r.summary), summary);
  EXPECT_EQ(summary["split"], "train");
  EXPECT_EQ(r.summary.normality.columns, static_cast<long long>(results.rows.size()));
  EXPECT_EQ(r.summary.normality.rows, static_cast<long long>(values.rows.size()));
  expect_same_summary(summary.get<NormalitySummary>(), r.summary);
  // Option errors: a bad --split is a UsageError, through the function and the binary (exit 2).
  o.split = "everything";
  o.out = dir / "eig2";
  EXPECT_THROW(run_eigenprojection_study(o, Progress(false)), UsageError);
  const auto both = run_ledvae("study eigenprojections --model " + (dir / "model").string() + " --data " + (dir / "pop").string() +
                               " --subjects " + (dir / "pop" / "subjects.csv").string() + " --out " + (dir / "eig3").string());
  EXPECT_EQ(both.exit_code, 2) << both.output;
  EXPECT_NE(both.output.find("not both"), std::string::npos) << both.output;
}

}  // namespace
}  // namespace ledvae
