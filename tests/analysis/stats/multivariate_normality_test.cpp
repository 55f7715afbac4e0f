#include "analysis/stats/multivariate_normality.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"

namespace ledvae {
namespace {

Eigen::MatrixXd oracle_rows() {
  Eigen::MatrixXd X(40, 3);
  for (int i = 0; i < 40; ++i) X.row(i) << std::sin(i), std::cos(1.3 * i) + 0.2 * std::sin(i), ((7 * i) % 11) / 11.0;
  return X;
}

double relative(double value, double oracle) { return std::fabs(value - oracle) / std::fabs(oracle); }

// Below n = 20 the skewness statistic carries MVN's small-sample factor k (here 1152 / 870).
// Oracle: tests/oracles/stats_oracles.py (NumPy + SciPy 1.10.1, MVN 5.9's formulas), rows 0..14.
TEST(Mardia, AppliesTheSmallSampleFactorBelowTwentyObservations) {
  const MardiaResult r = mardia(oracle_rows().topRows(15));
  EXPECT_TRUE(r.small_sample);
  EXPECT_LT(relative(r.skewness, 1.34518999209), 1e-9);
  EXPECT_LT(relative(r.skewness_statistic, 4.45304273245), 1e-9);
  EXPECT_LT(relative(r.skewness_p, 0.924604305876), 1e-8);
  EXPECT_FALSE(mardia(oracle_rows().topRows(20)).small_sample);
}

// Oracle: tests/oracles/stats_oracles.R (MVN 5.9's formulas in R 4.2).
TEST(Mardia, MatchesTheROracle) {
  const MardiaResult r = mardia(oracle_rows());
  EXPECT_LT(relative(r.skewness, 1.350512513869), 1e-9);
  EXPECT_LT(relative(r.skewness_statistic, 9.003416759129), 1e-9);
  EXPECT_DOUBLE_EQ(r.skewness_df, 10.0);
  EXPECT_LT(relative(r.skewness_p, 0.531779343720), 1e-8);
  EXPECT_LT(relative(r.kurtosis, 10.820522492868), 1e-9);
  EXPECT_LT(relative(r.kurtosis_z, -2.413022463815), 1e-9);
  EXPECT_LT(relative(r.kurtosis_p, 0.015820844453), 1e-8);
}

TEST(HenzeZirkler, MatchesTheROracle) {
  const HenzeZirklerResult r = henze_zirkler(oracle_rows());
  EXPECT_LT(relative(r.statistic, 1.349195858884946), 1e-9);
  EXPECT_LT(relative(r.p_value, 0.000306528263644), 1e-7);
}

TEST(MultivariateNormality, IsAffineInvariant) {
  const Eigen::MatrixXd X = oracle_rows();
  Eigen::Matrix3d A;
  A << 2, 0.5, 0, -1, 1, 0.3, 0, 0.2, 4;
  const Eigen::MatrixXd Y = (X * A.transpose()).rowwise() + Eigen::RowVector3d(5, -2, 1);
  EXPECT_NEAR(mardia(Y).skewness, mardia(X).skewness, 1e-9);
  EXPECT_NEAR(henze_zirkler(Y).statistic, henze_zirkler(X).statistic, 1e-9);
}

TEST(MultivariateNormality, RefusesSingularCovariance) {
  Eigen::MatrixXd X = oracle_rows();
  X.col(2) = X.col(0) * 2.0 - X.col(1);
  EXPECT_THROW(mardia(X), InputError);
  EXPECT_THROW(henze_zirkler(X.topRows(3)), InputError);
}

// Calibration: Gaussian rows (n = 100, p = 3) are rejected at about the nominal rate (Mardia's
// skewness is known to be conservative at this n), a two-component mixture nearly always.
TEST(MultivariateNormality, NullRateAndPowerOnAMixture) {
  const int sets = 400;
  int skew = 0, kurt = 0, hz = 0;
  for (int s = 0; s < sets; ++s) {
    Rng rng = Rng::stream(99, static_cast<std::uint64_t>(s));
    Eigen::MatrixXd X(100, 3);
    for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = rng.normal();
    const MardiaResult m = mardia(X);
    skew += m.skewness_p < 0.05;
    kurt += m.kurtosis_p < 0.05;
    hz += henze_zirkler(X).p_value < 0.05;
  }
  std::printf("Gaussian n = 100, p = 3, rejection at 0.05: Mardia skewness %.4f, kurtosis %.4f, Henze-Zirkler %.4f\n",
              skew / double(sets), kurt / double(sets), hz / double(sets));
  EXPECT_GT(skew / double(sets), 0.01);
  EXPECT_LT(skew / double(sets), 0.08);
  EXPECT_GT(kurt / double(sets), 0.01);
  EXPECT_LT(kurt / double(sets), 0.08);
  EXPECT_GT(hz / double(sets), 0.02);
  EXPECT_LT(hz / double(sets), 0.08);
  int mixture_hz = 0;
  for (int s = 0; s < 50; ++s) {
    Rng rng = Rng::stream(5, static_cast<std::uint64_t>(s));
    Eigen::MatrixXd X(200, 3);
    for (Eigen::Index i = 0; i < X.rows(); ++i)
      for (Eigen::Index c = 0; c < 3; ++c) X(i, c) = rng.normal() + (c == 0 ? (i % 2 ? 2.5 : -2.5) : 0.0);
    mixture_hz += henze_zirkler(X).p_value < 0.05;
  }
  std::printf("mixture n = 200: Henze-Zirkler rejected %d of 50\n", mixture_hz);
  EXPECT_GE(mixture_hz, 45);
}

}  // namespace
}  // namespace ledvae
