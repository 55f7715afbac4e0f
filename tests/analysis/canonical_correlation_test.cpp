#include "analysis/canonical_correlation.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ledvae {
namespace {

// Oracle from spec/STATISTICS.md (SciPy/R): canonical correlations 0.89503178, 0.10609602.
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
