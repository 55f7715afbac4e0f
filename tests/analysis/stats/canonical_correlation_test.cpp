#include "analysis/stats/canonical_correlation.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ledvae {
namespace {

// Oracle computed with SciPy 1.10.1: canonical correlations 0.89503178, 0.10609602.
TEST(CanonicalCorrelation, MatchesTheSpecOracle) {
  Eigen::MatrixXd X(40, 3), Y(40, 2);
  for (int i = 0; i < 40; ++i) {
    X.row(i) << std::sin(i), std::cos(1.3 * i), ((7 * i) % 11) / 11.0;
    Y.row(i) << X(i, 0) + 0.5 * std::sin(2.1 * i + 0.3), 0.3 * X(i, 2) + std::cos(0.7 * i);
  }
  const Eigen::VectorXd r = canonical_correlations(X, Y);
  ASSERT_EQ(r.size(), 2);
  EXPECT_NEAR(r[0], 0.89503178, 1e-7);
  EXPECT_NEAR(r[1], 0.10609602, 1e-7);
  EXPECT_NEAR(pearson_correlation(X.col(0), 2.0 * X.col(0).array() + 1.0), 1.0, 1e-12);
}

}  // namespace
}  // namespace ledvae

namespace ledvae {
namespace {

// Oracle: Wilks' Lambda and Rao's F by the formulas of R's candisc::Wilks (SciPy 1.10.1).
TEST(CanonicalCorrelation, WilksLambdaAndRaoFMatchTheSpecOracle) {
  Eigen::MatrixXd X(40, 3), Y(40, 2);
  for (int i = 0; i < 40; ++i) {
    X.row(i) << std::sin(i), std::cos(1.3 * i), ((7 * i) % 11) / 11.0;
    Y.row(i) << X(i, 0) + 0.5 * std::sin(2.1 * i + 0.3), 0.3 * X(i, 2) + std::cos(0.7 * i);
  }
  const auto t = canonical_correlation_tests(X, Y);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_NEAR(t[0].wilks, 0.19667902, 1e-8);
  EXPECT_NEAR(t[0].f, 14.640118, 1e-5);
  EXPECT_DOUBLE_EQ(t[0].df1, 6.0);
  EXPECT_NEAR(t[0].df2, 70.0, 1e-12);
  EXPECT_NEAR(t[0].p_value / 9.4276e-11, 1.0, 1e-5);
  EXPECT_NEAR(t[1].wilks, 0.98874364, 1e-8);
  EXPECT_NEAR(t[1].f, 0.20492123, 1e-7);
  EXPECT_DOUBLE_EQ(t[1].df1, 2.0);
  EXPECT_NEAR(t[1].df2, 36.0, 1e-12);
  EXPECT_NEAR(t[1].p_value, 0.81565521, 1e-7);
}

// The Rohwer example of the candisc documentation: p = 5, q = 3, N = 69 gives F on (15, 168.8) df;
// only the degrees of freedom depend on the dimensions alone, so they are what this checks.
TEST(CanonicalCorrelation, RaoDegreesOfFreedomForTheRohwerShape) {
  Eigen::MatrixXd X(69, 5), Y(69, 3);
  for (int i = 0; i < 69; ++i) {
    for (int c = 0; c < 5; ++c) X(i, c) = std::sin(1.1 * i * (c + 1) + c);
    for (int c = 0; c < 3; ++c) Y(i, c) = std::cos(0.7 * i * (c + 2)) + 0.3 * X(i, c);
  }
  const auto t = canonical_correlation_tests(X, Y);
  EXPECT_DOUBLE_EQ(t[0].df1, 15.0);
  EXPECT_NEAR(t[0].df2, 168.8, 0.05);
}

}  // namespace
}  // namespace ledvae
