#include "analysis/stats/mahalanobis.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"

namespace ledvae {
namespace {

// Oracle: tests/oracles/stats_oracles.py (NumPy + SciPy chi2/f).
TEST(ReferenceCohort, MatchesTheScipyOracle) {
  Eigen::MatrixXd R(25, 3);
  for (int i = 0; i < 25; ++i) R.row(i) << std::sin(i), std::cos(2 * i), ((3 * i) % 7) / 7.0;
  const ReferenceCohort cohort(R);
  const ReferenceCohort::Deviation d = cohort.deviation(Eigen::Vector3d(0.9, -0.4, 0.8));
  EXPECT_NEAR(d.d2, 4.0594458774409174, 1e-10);
  EXPECT_NEAR(d.distance, std::sqrt(4.0594458774409174), 1e-10);
  EXPECT_NEAR(d.chi2_percentile, 74.48838164503677, 1e-8);
  EXPECT_NEAR(d.f_percentile, 66.44485958639119, 1e-8);
  EXPECT_NEAR(d.p_value, 1 - 0.6644485958639119, 1e-10);
  EXPECT_NEAR(d.z[0], (0.9 - cohort.mean()[0]) / cohort.sd()[0], 1e-14);
  EXPECT_NEAR(cohort.deviation(cohort.mean()).d2, 0.0, 1e-20);
}

TEST(ReferenceCohort, RefusesTooFewSubjectsAndConstants) {
  EXPECT_THROW(ReferenceCohort(Eigen::MatrixXd::Random(3, 3)), InputError);
  Eigen::MatrixXd R = Eigen::MatrixXd::Random(20, 3);
  R.col(1).setConstant(0.5);
  EXPECT_THROW(ReferenceCohort{R}, InputError);
}

// How often a subject drawn from the reference's own distribution is flagged: per region above the
// 95th percentile (exact and chi^2), and "any region" under the Holm rule across 12 regions. Each draw
// is a fresh reference of n subjects and a fresh subject, per region from N(0, L L') with a region's
// own correlated covariance.
struct FlagRates {
  std::vector<double> exact, chi2;  // per region
  double any_holm = 0;
};

FlagRates null_flag_rates(int n, int draws, std::uint64_t seed) {
  const int regions = 12, kappa = 5;
  std::vector<Eigen::MatrixXd> L;
  Rng shape(seed);
  for (int r = 0; r < regions; ++r) {
    Eigen::MatrixXd A(kappa, kappa);
    for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = shape.normal();
    L.push_back((A * A.transpose() + Eigen::MatrixXd::Identity(kappa, kappa)).llt().matrixL());
  }
  FlagRates rates{std::vector<double>(regions, 0.0), std::vector<double>(regions, 0.0), 0.0};
  for (int d = 0; d < draws; ++d) {
    Rng rng = Rng::stream(seed, static_cast<std::uint64_t>(d));
    Eigen::VectorXd p(regions);
    for (int r = 0; r < regions; ++r) {
      Eigen::MatrixXd Z(n + 1, kappa);
      for (Eigen::Index i = 0; i < Z.size(); ++i) Z.data()[i] = rng.normal();
      const Eigen::MatrixXd X = Z * L[r].transpose();
      const ReferenceCohort::Deviation dev = ReferenceCohort(X.topRows(n)).deviation(X.row(n).transpose());
      rates.exact[r] += (dev.f_percentile > 95) / static_cast<double>(draws);
      rates.chi2[r] += (dev.chi2_percentile > 95) / static_cast<double>(draws);
      p[r] = dev.p_value;
    }
    rates.any_holm += flag_deviating_regions(p).any / static_cast<double>(draws);
  }
  return rates;
}

// 10,000 draws (the binomial sd of a 5 % rate is then 0.22 %, so [4 %, 6 %] is +-4.5 sd for each of the
// 24 region rates); Holm's familywise rate for 12 independent regions is 1 - (1 - 0.05/12)^12 = 4.9 %.
TEST(ReferenceCohort, ExactPercentileAndHolmFlagsAreCalibratedAtSmallAndLargeN) {
  for (const int n : {30, 300}) {
    const FlagRates rates = null_flag_rates(n, 10000, 17 + n);
    for (size_t r = 0; r < rates.exact.size(); ++r) {
      EXPECT_GE(rates.exact[r], 0.04) << "n = " << n << ", region " << r;
      EXPECT_LE(rates.exact[r], 0.06) << "n = " << n << ", region " << r;
    }
    EXPECT_GE(rates.any_holm, 0.04) << "n = " << n;
    EXPECT_LE(rates.any_holm, 0.06) << "n = " << n;
    std::printf("n = %d: exact region rates %.4f..%.4f, chi2 %.4f..%.4f, any region (Holm) %.4f\n", n,
                *std::min_element(rates.exact.begin(), rates.exact.end()), *std::max_element(rates.exact.begin(), rates.exact.end()),
                *std::min_element(rates.chi2.begin(), rates.chi2.end()), *std::max_element(rates.chi2.begin(), rates.chi2.end()),
                rates.any_holm);
    if (n == 30) {  // the chi^2 percentile, which the profile used to flag with, flags far too often here
      for (double rate : rates.chi2) EXPECT_GT(rate, 0.09);
    }
  }
}

TEST(RegionFlags, HolmAcrossRegions) {
  // Holm of (0.001, 0.02, 0.04, 0.5): 0.004, 0.06, 0.08, 0.5.
  const RegionFlags f = flag_deviating_regions(Eigen::Vector4d(0.02, 0.001, 0.5, 0.04));
  EXPECT_NEAR(f.holm_p[1], 0.004, 1e-15);
  EXPECT_NEAR(f.holm_p[0], 0.06, 1e-15);
  EXPECT_NEAR(f.holm_p[3], 0.08, 1e-15);
  EXPECT_EQ(f.deviates, (std::vector<bool>{false, true, false, false}));
  EXPECT_TRUE(f.any);
  EXPECT_FALSE(flag_deviating_regions(Eigen::Vector2d(0.03, 0.04)).any);
}

}  // namespace
}  // namespace ledvae
