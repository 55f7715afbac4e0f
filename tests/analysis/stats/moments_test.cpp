#include "analysis/stats/moments.h"

#include <gtest/gtest.h>

#include <cmath>

#include "analysis/core/errors.h"

namespace ledvae {
namespace {

TEST(Moments, MatchHandComputedValues) {
  Eigen::VectorXd x(4);
  x << 1, 2, 3, 10;  // mean 4, deviations -3 -2 -1 6: m2 = 12.5, m3 = 45, m4 = 348.5
  const Moments m = moments(x);
  EXPECT_DOUBLE_EQ(m.mean, 4.0);
  EXPECT_NEAR(m.sd, std::sqrt(50.0 / 3.0), 1e-14);
  EXPECT_NEAR(m.skewness, 45.0 / std::pow(12.5, 1.5), 1e-14);
  EXPECT_NEAR(m.excess_kurtosis, 348.5 / (12.5 * 12.5) - 3.0, 1e-14);
}

TEST(Moments, RequireTestableNamesTheProblem) {
  Eigen::VectorXd x(3);
  x << 1, 1, 1;
  EXPECT_THROW(require_testable(x, 2, "test"), InputError);
  EXPECT_THROW(require_testable(x.head(1), 2, "test"), InputError);
}

}  // namespace
}  // namespace ledvae
