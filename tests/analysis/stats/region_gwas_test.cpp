#include "analysis/stats/region_gwas.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/special_functions/beta.hpp>
#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"
#include "analysis/stats/gwas_summary.h"

namespace ledvae {
namespace {

// The definition, densely: drop the subjects with a missing call, regress the covariates out of the codes
// and the dosage by least squares, r^2 = the squared first canonical correlation (largest singular value
// of Qy' qg), F and p from Boost's F distribution.
struct Dense {
  double r2 = 0, f = 0, df2 = 0, p = 1;
  int observed = 0;
};

Dense dense_test(const Eigen::MatrixXd& Y, const Eigen::MatrixXd& C, const Eigen::VectorXf& g) {
  std::vector<int> rows;
  for (Eigen::Index i = 0; i < g.size(); ++i)
    if (!std::isnan(g[i])) rows.push_back(static_cast<int>(i));
  const Eigen::Index m = static_cast<Eigen::Index>(rows.size());
  Eigen::MatrixXd y(m, Y.cols()), c(m, C.cols());
  Eigen::VectorXd x(m);
  for (Eigen::Index k = 0; k < m; ++k) {
    y.row(k) = Y.row(rows[static_cast<size_t>(k)]);
    c.row(k) = C.row(rows[static_cast<size_t>(k)]);
    x[k] = g[rows[static_cast<size_t>(k)]];
  }
  const auto residual = [&](const Eigen::MatrixXd& a) -> Eigen::MatrixXd { return a - c * c.colPivHouseholderQr().solve(a); };
  const Eigen::MatrixXd ry = residual(y);
  const Eigen::VectorXd rx = residual(x);
  const Eigen::MatrixXd qy = Eigen::HouseholderQR<Eigen::MatrixXd>(ry).householderQ() * Eigen::MatrixXd::Identity(m, ry.cols());
  const double s = Eigen::JacobiSVD<Eigen::MatrixXd>(qy.transpose() * (rx / rx.norm())).singularValues()[0];
  Dense d;
  d.r2 = s * s;
  d.observed = static_cast<int>(m);
  const double df1 = static_cast<double>(Y.cols());
  d.df2 = static_cast<double>(m) - static_cast<double>(C.cols()) - df1;
  d.f = (d.r2 / df1) / ((1 - d.r2) / d.df2);
  d.p = boost::math::cdf(boost::math::complement(boost::math::fisher_f(df1, d.df2), d.f));
  return d;
}

struct Cohort {
  std::vector<Eigen::MatrixXd> regions;
  Eigen::MatrixXd all, covariates;
  Eigen::MatrixXf dosages;
};

// n subjects, three regions of kappa 1, 3 and 4 (the regions correlated, as in faces), an intercept,
// age and a two-level factor; `variants` dosages with missing calls at `missing_rate`.
Cohort make_cohort(int n, int variants, double missing_rate, std::uint64_t seed) {
  Rng rng(seed);
  Cohort c;
  c.covariates.resize(n, 3);
  for (int i = 0; i < n; ++i) c.covariates.row(i) << 1, 30 + 20 * rng.uniform(), rng.uniform() < 0.4 ? 1.0 : 0.0;
  const int kappas[3] = {1, 3, 4};
  Eigen::VectorXd shared(n);
  for (int i = 0; i < n; ++i) shared[i] = rng.normal();
  for (int kappa : kappas) {
    Eigen::MatrixXd y(n, kappa);
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < kappa; ++k) y(i, k) = rng.normal() + 0.5 * shared[i] + 0.03 * c.covariates(i, 1);
    c.regions.push_back(y);
  }
  c.all.resize(n, 8);
  c.all << c.regions[0], c.regions[1], c.regions[2];
  c.dosages.resize(n, variants);
  for (int v = 0; v < variants; ++v) {
    const double maf = 0.02 + 0.46 * rng.uniform();
    for (int i = 0; i < n; ++i)
      c.dosages(i, v) = rng.uniform() < missing_rate ? NAN : static_cast<float>((rng.uniform() < maf) + (rng.uniform() < maf));
  }
  return c;
}

TEST(RegionGwas, CompleteCaseEqualsDroppingTheMissingSubjectsDensely) {
  const Cohort c = make_cohort(160, 40, 0.05, 3);
  const RegionGwas gwas(c.regions, {"a", "b", "c"}, c.covariates);
  const BlockTests t = gwas.test(c.dosages, MissingCalls::CompleteCase);
  ASSERT_EQ(t.r2.rows(), 4);
  int with_missing = 0;
  for (Eigen::Index v = 0; v < c.dosages.cols(); ++v) {
    ASSERT_TRUE(t.tested[static_cast<size_t>(v)]) << v;
    for (int test = 0; test < 4; ++test) {
      const Eigen::MatrixXd& y = test < 3 ? c.regions[static_cast<size_t>(test)] : c.all;
      const Dense d = dense_test(y, c.covariates, c.dosages.col(v));
      EXPECT_NEAR(t.r2(test, v), d.r2, 1e-9) << test << " x " << v;
      EXPECT_EQ(t.observed[v], d.observed);
      EXPECT_EQ(t.df2(test, v), d.df2);
      EXPECT_NEAR(t.p(test, v), d.p, 1e-9 * d.p + 1e-300) << test << " x " << v;
      EXPECT_NEAR(t.f(test, v), d.f, 1e-7 * d.f);
    }
    with_missing += t.observed[v] < 160;
  }
  EXPECT_GT(with_missing, 30) << "most variants should have a missing call";
}

TEST(RegionGwas, MeanImputationTestsEverySubjectWithTheMeanDosage) {
  const Cohort c = make_cohort(120, 10, 0.05, 4);
  const RegionGwas gwas(c.regions, {"a", "b", "c"}, c.covariates);
  const BlockTests t = gwas.test(c.dosages, MissingCalls::MeanImputation);
  for (Eigen::Index v = 0; v < c.dosages.cols(); ++v) {
    Eigen::VectorXf filled = c.dosages.col(v);
    double sum = 0;
    int present = 0;
    for (Eigen::Index i = 0; i < filled.size(); ++i)
      if (!std::isnan(filled[i])) sum += filled[i], ++present;
    for (Eigen::Index i = 0; i < filled.size(); ++i)
      if (std::isnan(filled[i])) filled[i] = static_cast<float>(sum / present);
    EXPECT_EQ(t.observed[v], 120);
    EXPECT_NEAR(t.alt_frequency[v], sum / present / 2, 1e-12);
    for (int test = 0; test < 4; ++test) {
      const Dense d = dense_test(test < 3 ? c.regions[static_cast<size_t>(test)] : c.all, c.covariates, filled);
      EXPECT_NEAR(t.r2(test, v), d.r2, 1e-6) << test << " x " << v;  // the mean is rounded to float in `filled`
    }
  }
}

// With one latent the test is the linear regression's t test: F = t^2 on (1, n - c - 1).
TEST(RegionGwas, OneLatentIsTheRegressionTTest) {
  const Cohort c = make_cohort(90, 5, 0.0, 5);
  const RegionGwas gwas({c.regions[0]}, {"a"}, c.covariates);
  const BlockTests t = gwas.test(c.dosages, MissingCalls::CompleteCase);
  for (Eigen::Index v = 0; v < 5; ++v) {
    Eigen::MatrixXd X(90, 4);
    X << c.covariates, c.dosages.col(v).cast<double>();
    const Eigen::VectorXd y = c.regions[0].col(0);
    const Eigen::VectorXd beta = X.colPivHouseholderQr().solve(y);
    const double rss = (y - X * beta).squaredNorm(), df = 90 - 4;
    const Eigen::MatrixXd inverse = (X.transpose() * X).inverse();
    const double tstat = beta[3] / std::sqrt(rss / df * inverse(3, 3));
    EXPECT_NEAR(t.f(0, v), tstat * tstat, 1e-8 * tstat * tstat);
    EXPECT_EQ(t.df2(0, v), df);
  }
}

// Null codes: lambda_GC within 1 +- 0.05 and the type-I error at 0.05 within [0.045, 0.055] over
// 120,000 region tests (10,000 variants x 12 regions of 5 latents, complete-case with missing calls).
TEST(RegionGwas, NullAssociationsAreCalibrated) {
  const int n = 400, regions = 12, variants = 10000;
  Rng rng(9);
  std::vector<Eigen::MatrixXd> codes;
  std::vector<std::string> names;
  for (int r = 0; r < regions; ++r) {
    Eigen::MatrixXd y(n, 5);
    for (Eigen::Index i = 0; i < y.size(); ++i) y.data()[i] = rng.normal();
    codes.push_back(y);
    names.push_back("r" + std::to_string(r));
  }
  Eigen::MatrixXd C(n, 2);
  for (int i = 0; i < n; ++i) C.row(i) << 1, rng.normal();
  const RegionGwas gwas(codes, names, C);
  std::vector<InflationAccumulator> per_region(regions);
  InflationAccumulator all;
  for (int block = 0; block < variants / 1000; ++block) {
    Eigen::MatrixXf g(n, 1000);
    for (int v = 0; v < 1000; ++v) {
      const double maf = 0.05 + 0.45 * rng.uniform();
      for (int i = 0; i < n; ++i) g(i, v) = rng.uniform() < 0.01 ? NAN : static_cast<float>((rng.uniform() < maf) + (rng.uniform() < maf));
    }
    const BlockTests t = gwas.test(g, MissingCalls::CompleteCase);
    for (Eigen::Index v = 0; v < 1000; ++v)
      for (int r = 0; r < regions; ++r) {
        per_region[static_cast<size_t>(r)].add(t.minus_log10_p(r, v));
        all.add(t.minus_log10_p(r, v));
      }
  }
  ASSERT_EQ(all.count(), 120000);
  std::printf("null: lambda_GC %.4f, type-I error at 0.05 %.4f over %lld tests\n", all.lambda_gc(), all.share_below_0_05(), all.count());
  EXPECT_NEAR(all.lambda_gc(), 1.0, 0.05);
  EXPECT_GE(all.share_below_0_05(), 0.045);
  EXPECT_LE(all.share_below_0_05(), 0.055);
  for (const InflationAccumulator& r : per_region) EXPECT_NEAR(r.lambda_gc(), 1.0, 0.1);
}

// A variant that moves one region's codes is found there (p < 5e-8) and in no other region.
TEST(RegionGwas, APlantedVariantIsFoundInItsRegionOnly) {
  Cohort c = make_cohort(800, 30, 0.02, 6);
  for (int i = 0; i < 800; ++i)
    if (!std::isnan(c.dosages(i, 7))) c.regions[1](i, 2) += 0.5 * (c.dosages(i, 7) - 1);
  c.all << c.regions[0], c.regions[1], c.regions[2];
  const RegionGwas gwas(c.regions, {"a", "b", "c"}, c.covariates);
  const BlockTests t = gwas.test(c.dosages, MissingCalls::CompleteCase);
  EXPECT_GT(t.minus_log10_p(1, 7), -std::log10(5e-8));
  EXPECT_GT(t.minus_log10_p(3, 7), -std::log10(5e-8));  // the omnibus
  EXPECT_LT(t.minus_log10_p(0, 7), -std::log10(5e-8));
  EXPECT_LT(t.minus_log10_p(2, 7), -std::log10(5e-8));
}

TEST(RegionGwas, MonomorphicAndCovariateLockedVariantsAreNotTested) {
  const Cohort c = make_cohort(50, 3, 0.0, 7);
  Eigen::MatrixXf g = c.dosages;
  g.col(0).setConstant(2);                                      // monomorphic
  g.col(1) = c.covariates.col(2).cast<float>();                 // the dummy covariate itself
  g(0, 2) = NAN;
  const RegionGwas gwas(c.regions, {"a", "b", "c"}, c.covariates);
  const BlockTests t = gwas.test(g, MissingCalls::CompleteCase);
  EXPECT_FALSE(t.tested[0]);
  EXPECT_FALSE(t.tested[1]);
  EXPECT_TRUE(t.tested[2]);
  EXPECT_TRUE(std::isnan(t.p(0, 0)));
  EXPECT_EQ(t.observed[2], 49);
}

TEST(RegionGwas, CollinearCodesAreRefusedNamingTheRegion) {
  Cohort c = make_cohort(40, 1, 0.0, 8);
  c.regions[1].col(2) = c.regions[1].col(0) * 2 + c.covariates.col(1);
  try {
    RegionGwas gwas(c.regions, {"nose", "jaw", "ears"}, c.covariates);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("jaw"), std::string::npos) << e.what();
  }
}

// -log10 p against Boost's regularised incomplete beta in long double, from moderate p down to 1e-1000.
TEST(RegionGwas, MinusLog10PHoldsFarBelowTheSmallestDouble) {
  for (const double r2 : {0.01, 0.2, 0.5, 0.9, 0.99, 0.999999}) {
    for (const auto& [df1, df2] : {std::pair<double, double>{5, 1990}, {1, 300}, {60, 2000}}) {
      const long double p = boost::math::ibeta(static_cast<long double>(df2 / 2), static_cast<long double>(df1 / 2), 1.0L - r2);
      if (p == 0) continue;  // beyond long double too
      const double expected = static_cast<double>(-std::log10(p));
      EXPECT_NEAR(minus_log10_p_of_r2(r2, df1, df2), expected, 1e-9 * expected + 1e-12) << r2 << " " << df1 << " " << df2;
    }
  }
  EXPECT_GT(minus_log10_p_of_r2(0.999999, 5, 1990), 1000.0);
}

}  // namespace
}  // namespace ledvae
