#include "analysis/stats/mahalanobis.h"

#include <gtest/gtest.h>

#include <cmath>

#include "analysis/core/errors.h"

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
  EXPECT_NEAR(d.z[0], (0.9 - cohort.mean()[0]) / cohort.sd()[0], 1e-14);
  EXPECT_NEAR(cohort.deviation(cohort.mean()).d2, 0.0, 1e-20);
}

TEST(ReferenceCohort, RefusesTooFewSubjectsAndConstants) {
  EXPECT_THROW(ReferenceCohort(Eigen::MatrixXd::Random(3, 3)), InputError);
  Eigen::MatrixXd R = Eigen::MatrixXd::Random(20, 3);
  R.col(1).setConstant(0.5);
  EXPECT_THROW(ReferenceCohort{R}, InputError);
}

}  // namespace
}  // namespace ledvae
