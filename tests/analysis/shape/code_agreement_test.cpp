#include "analysis/shape/code_agreement.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "analysis/core/random.h"

namespace ledvae {
namespace {

// An affine copy correlates 1 (or -1 with a negative slope); independent noise near 0; the mean
// absolute difference is the exact mean |mu - zhat| per region.
TEST(CodeAgreement, CorrelationAndDifferencePerRegion) {
  Rng rng(3);
  const int m = 4000, kappa = 2;
  Eigen::MatrixXd zhat(m, 3 * kappa), mu(m, 3 * kappa);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < 3 * kappa; ++j) zhat(i, j) = rng.normal();
  mu.leftCols(2) = 2 * zhat.leftCols(2).array() + 1;    // region a: affine copies
  mu.middleCols(2, 2) = -zhat.middleCols(2, 2);        // region b: negated
  for (int i = 0; i < m; ++i)
    for (int j = 4; j < 6; ++j) mu(i, j) = rng.normal();  // region c: unrelated
  const std::vector<RegionAgreement> a = code_agreement(mu, zhat, {"a", "b", "c"}, kappa);
  ASSERT_EQ(a.size(), 3u);
  EXPECT_NEAR(a[0].correlation, 1.0, 1e-12);
  EXPECT_NEAR(a[1].correlation, -1.0, 1e-12);
  EXPECT_NEAR(a[2].correlation, 0.0, 0.05);  // 3 standard errors of a correlation with n = 4000
  EXPECT_NEAR(a[0].mean_abs_difference, ((zhat.leftCols(2).array() + 1).abs()).mean(), 1e-12);
  EXPECT_NEAR(a[1].mean_abs_difference, 2 * zhat.middleCols(2, 2).cwiseAbs().mean(), 1e-12);
  EXPECT_EQ(smallest_correlation(a), a[1].correlation);
  EXPECT_THROW(code_agreement(mu, zhat, {"a", "b"}, kappa), std::invalid_argument);
  EXPECT_THROW(code_agreement(mu.topRows(1), zhat.topRows(1), {"a", "b", "c"}, kappa), std::invalid_argument);
}

}  // namespace
}  // namespace ledvae
