// `study associate`: run_associate finds a planted variant-region association with the p-value of the
// equivalent regression F test (computed here independently, by least squares), nulls are not; the
// command refuses missing genotypes and bad dosages with exit 3.
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <boost/math/distributions/fisher_f.hpp>
#include <fstream>
#include <nlohmann/json.hpp>

#include "analysis/io/csv.h"
#include "analysis/core/files.h"
#include "analysis/core/errors.h"
#include "analysis/core/progress.h"
#include "analysis/core/random.h"
#include "studies/associate_study.h"
#include "test_support.h"

namespace ledvae {
namespace {

using testing::run_ledvae;
using testing::ScratchDir;

double residual_sum_of_squares(const Eigen::MatrixXd& X, const Eigen::VectorXd& y) {
  const Eigen::VectorXd beta = X.colPivHouseholderQr().solve(y);
  return (y - X * beta).squaredNorm();
}

constexpr int n = 300, variants = 40, kappa = 3;

// n subjects, three regions of kappa latents, `variants` dosages; jaw_1 carries variant 0, variant 1 is
// monomorphic, one dosage of variant 2 is missing; every code drifts with age.
struct Planted {
  Eigen::MatrixXd codes, dosage;
  Eigen::VectorXd age;
};

Planted write_planted_cohort(const std::filesystem::path& dir) {
  Rng rng(21);
  Planted d{Eigen::MatrixXd(n, 3 * kappa), Eigen::MatrixXd(n, variants), Eigen::VectorXd(n)};
  Eigen::MatrixXd& codes = d.codes;
  Eigen::MatrixXd& dosage = d.dosage;
  Eigen::VectorXd& age = d.age;
  for (int s = 0; s < n; ++s) {
    age[s] = 30 + 20 * rng.uniform();
    for (int v = 0; v < variants; ++v) {
      const double maf = v == 1 ? 0.0 : 0.1 + 0.3 * (v % 5) / 4.0;  // variant 1 is monomorphic
      dosage(s, v) = (rng.uniform() < maf) + (rng.uniform() < maf);
    }
    for (int c = 0; c < 3 * kappa; ++c) codes(s, c) = rng.normal() + 0.02 * age[s];
    codes(s, kappa) += 1.5 * (dosage(s, 0) - 0.5);  // jaw_1 carries variant 0
  }
  {
    std::ofstream c(dir / "codes.csv"), g(dir / "g.csv"), subjects(dir / "subjects.csv");
    c.precision(17);
    g.precision(17);
    subjects.precision(17);
    c << "subject";
    for (const char* r : {"nose", "jaw", "ears"})
      for (int k = 1; k <= kappa; ++k) c << ',' << r << '_' << k;
    c << '\n';
    g << "subject";
    for (int v = 0; v < variants; ++v) g << ",rs" << 1000 + v;
    g << '\n';
    subjects << "subject,age\n";
    for (int s = 0; s < n; ++s) {
      c << 's' << s;
      for (int k = 0; k < 3 * kappa; ++k) c << ',' << codes(s, k);
      c << '\n';
      g << 's' << s;
      for (int v = 0; v < variants; ++v) g << ',' << (s == 7 && v == 2 ? std::string("NA") : std::to_string(static_cast<int>(dosage(s, v))));
      g << '\n';
      subjects << 's' << s << ',' << age[s] << '\n';
    }
  }
  return d;
}

AssociateOptions planted_options(const ScratchDir& dir) {
  AssociateOptions o;
  o.codes = dir / "codes.csv";
  o.genotypes = dir / "g.csv";
  o.subjects = dir / "subjects.csv";
  o.covariates = {"age"};
  o.chunk = 7;
  o.out = dir / "out";
  return o;
}

TEST(AssociateStudy, FindsThePlantedVariantWithTheRegressionFPValue) {
  ScratchDir dir;
  const Planted d = write_planted_cohort(dir.path());
  const Eigen::MatrixXd& codes = d.codes;
  const Eigen::MatrixXd& dosage = d.dosage;
  const Eigen::VectorXd& age = d.age;
  const AssociateResult r = run_associate(planted_options(dir), Progress(false));
  EXPECT_EQ(r.folder, dir / "out");
  const CsvTable t = read_csv(dir / "out" / "results.csv");
  ASSERT_EQ(t.rows.size(), 3u * (variants - 1));  // the monomorphic variant is skipped
  const AssociateSummary& summary = r.summary;
  EXPECT_EQ(summary.monomorphic_variants_skipped, 1);
  EXPECT_EQ(summary.missing_dosages_imputed, 1);
  EXPECT_EQ(summary.tests, t.rows.size());
  EXPECT_EQ(summary.subjects_analysed, n);
  EXPECT_EQ(summary.covariates, std::vector<std::string>{"age"});
  EXPECT_NEAR(summary.bonferroni_threshold, 0.05 / (3.0 * (variants - 1)), 1e-15);
  ASSERT_FALSE(summary.top.empty());
  EXPECT_EQ(summary.top[0].region, "jaw");
  EXPECT_EQ(summary.top[0].variant, "rs1000");
  // summary.json is the typed summary (no figures key: the study renders none), and reads back
  const auto written = nlohmann::json::parse(read_file_bytes(dir / "out" / "summary.json"));
  EXPECT_EQ(written, nlohmann::json(summary));
  EXPECT_EQ(nlohmann::json(written.get<AssociateSummary>()), written);
  EXPECT_FALSE(written.contains("figures"));
  EXPECT_EQ(written["top"][0]["variant"], "rs1000");
  // Independent check of every test of variant 0 and 3: the F test of the codes block in the
  // regression dosage ~ 1 + age + codes_w against dosage ~ 1 + age.
  int false_positives = 0;
  for (size_t row = 0; row < t.rows.size(); ++row) {
    const std::string region = t.rows[row][0], variant = t.rows[row][1];
    const int v = std::stoi(variant.substr(2)) - 1000, w = region == "nose" ? 0 : region == "jaw" ? 1 : 2;
    if (v != 0 && t.number(row, t.column("q")) < 0.05) ++false_positives;
    if (v != 0 && v != 3) continue;
    Eigen::MatrixXd X0(n, 2), X1(n, 2 + kappa);
    X0.col(0).setOnes();
    X0.col(1) = age;
    X1 << X0, codes.middleCols(w * kappa, kappa);
    const double rss0 = residual_sum_of_squares(X0, dosage.col(v)), rss1 = residual_sum_of_squares(X1, dosage.col(v));
    const double df2 = n - 2 - kappa;
    const double f = ((rss0 - rss1) / kappa) / (rss1 / df2);
    const double p = boost::math::cdf(boost::math::complement(boost::math::fisher_f(kappa, df2), f));
    EXPECT_NEAR(t.number(row, t.column("f")), f, 1e-6 * f) << region << " x " << variant;
    EXPECT_NEAR(t.number(row, t.column("df2")), df2, 1e-9);
    EXPECT_NEAR(t.number(row, t.column("p")) / p, 1.0, 1e-6) << region << " x " << variant;
    EXPECT_NEAR(t.number(row, t.column("canonical_correlation")), std::sqrt(1 - rss1 / rss0), 1e-8);
  }
  EXPECT_LE(false_positives, 2);
  // Rows are variant-major: rs1000 x nose, jaw, ears.
  EXPECT_EQ(t.rows[1][0] + " " + t.rows[1][1], "jaw rs1000");
  EXPECT_LT(t.number(1, t.column("q")), 1e-6);
}

// The command: the same table whatever the chunk size, and its summary line.
TEST(AssociateStudy, TheCommandWritesTheSameTableAndPrintsItsSummary) {
  ScratchDir dir;
  write_planted_cohort(dir.path());
  ASSERT_EQ(run_associate(planted_options(dir), Progress(false)).summary.tests, 3u * (variants - 1));
  const std::string first = read_file_bytes(dir / "out" / "results.csv");
  const auto printed = run_ledvae("study associate --codes " + (dir / "codes.csv").string() + " --genotypes " + (dir / "g.csv").string() +
                                  " --subjects " + (dir / "subjects.csv").string() + " --covariates age --force --out " + (dir / "out").string());
  ASSERT_EQ(printed.exit_code, 0) << printed.output;
  EXPECT_EQ(read_file_bytes(dir / "out" / "results.csv"), first);
  EXPECT_NE(printed.output.find("3 regions x 40 variants (1 monomorphic skipped), 300 subjects: 117 tests in "), std::string::npos) << printed.output;
  EXPECT_NE(printed.output.find("strongest: jaw x rs1000, r = "), std::string::npos) << printed.output;
  EXPECT_NE(printed.output.find("results: " + (dir / "out").string() + "\n"), std::string::npos) << printed.output;
}

TEST(AssociateStudy, BadOptionsAreUsageErrors) {
  ScratchDir dir;
  AssociateOptions no_subjects, no_chunk;
  no_subjects.codes = no_chunk.codes = dir / "codes.csv";
  no_subjects.genotypes = no_chunk.genotypes = dir / "g.csv";
  no_subjects.out = no_chunk.out = dir / "out";
  no_subjects.covariates = {"age"};
  no_chunk.chunk = 0;
  EXPECT_THROW(run_associate(no_subjects, Progress(false)), UsageError);
  EXPECT_THROW(run_associate(no_chunk, Progress(false)), UsageError);
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

TEST(AssociateStudy, RefusesMissingGenotypesAndBadDosages) {
  ScratchDir dir;
  testing::write_text(dir / "codes.csv", "subject,a_1,a_2\ns1,1,2\ns2,2,1\ns3,0,5\ns4,4,4\ns5,1,0\n");
  testing::write_text(dir / "g.csv", "subject,rs1\ns1,0\ns2,1\ns3,2\ns4,1\n");
  auto r = run_ledvae("study associate --codes " + (dir / "codes.csv").string() + " --genotypes " + (dir / "g.csv").string() +
                      " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.output.find("1 subject(s)"), std::string::npos) << r.output;
  testing::write_text(dir / "g.csv", "subject,rs1\ns1,0\ns2,1\ns3,2\ns4,3\ns5,1\n");
  r = run_ledvae("study associate --codes " + (dir / "codes.csv").string() + " --genotypes " + (dir / "g.csv").string() +
                 " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.output.find("line 5, column 'rs1'"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

}  // namespace
}  // namespace ledvae
