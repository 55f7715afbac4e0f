#include "analysis/stats/retest_noise.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"

namespace ledvae {
namespace {

Eigen::MatrixXd normal_draws(Rng& rng, Eigen::Index rows, const Eigen::MatrixXd& L) {
  Eigen::MatrixXd z(rows, L.rows());
  for (Eigen::Index i = 0; i < z.size(); ++i) z.data()[i] = rng.normal();
  return z * L.transpose();
}

// One latent: T^2 = d^2 / s^2 with s^2 = sum D_i^2 / n, so d / s is Student's t with n df and the p-value
// is the two-sided t tail. The t tail is written out for n = 2: P(|t_2| > x) = 1 - x / sqrt(2 + x^2).
TEST(RetestNoise, OneLatentIsTheTwoSidedTTestWithNDegreesOfFreedom) {
  Eigen::MatrixXd D(2, 1);
  D << 0.3, -0.5;
  const RetestNoise noise(D);
  const double s = std::sqrt((0.09 + 0.25) / 2), d = 0.7, x = d / s;
  const RetestNoise::Change c = noise.change(Eigen::VectorXd::Constant(1, d));
  EXPECT_NEAR(c.t2, x * x, 1e-12);
  EXPECT_NEAR(c.p_value, 1 - x / std::sqrt(2 + x * x), 1e-12);
  EXPECT_NEAR(c.z[0], x, 1e-12);
  // The 95 % half width is t_{2, 0.975} s = 4.302652729911275 s.
  EXPECT_NEAR(c.half_width_95[0], 4.302652729911275 * s, 1e-9);
  EXPECT_NEAR(noise.change(Eigen::VectorXd::Constant(1, 4.302652729911275 * s)).p_value, 0.05, 1e-9);
}

// Two latents: F(2, m) has the survival function (1 + 2 f / m)^(-m / 2), here with m = n - 1.
TEST(RetestNoise, TwoLatentsFollowTheClosedFormFTail) {
  Rng rng(4);
  Eigen::MatrixXd L(2, 2);
  L << 1, 0, 0.6, 0.5;
  const Eigen::MatrixXd D = normal_draws(rng, 9, L);
  const RetestNoise noise(D);
  const Eigen::Vector2d d(0.8, -1.1);
  const Eigen::MatrixXd S = D.transpose() * D / 9.0;
  const double t2 = d.dot(S.ldlt().solve(d)), f = t2 * 8 / (2 * 9);
  const RetestNoise::Change c = noise.change(d);
  EXPECT_NEAR(c.t2, t2, 1e-10);
  EXPECT_NEAR(c.p_value, std::pow(1 + 2 * f / 8, -4.0), 1e-12);
  EXPECT_NEAR(c.percentile, 100 * (1 - c.p_value), 1e-9);
  EXPECT_NEAR(noise.change(Eigen::Vector2d::Zero()).p_value, 1.0, 1e-15);
}

// A no-change pair of scans is flagged at the nominal rate for any noise covariance and any cohort
// size, the small ones included (a fresh cohort and a fresh pair each draw).
TEST(RetestNoise, NoChangeIsFlaggedAtTheNominalRate) {
  Rng shape(11);
  Eigen::MatrixXd A(4, 4);
  for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = shape.normal();
  const Eigen::MatrixXd L = Eigen::MatrixXd((A * A.transpose() + 0.1 * Eigen::MatrixXd::Identity(4, 4)).llt().matrixL());
  for (const int n : {6, 30}) {
    const int draws = 20000;
    int flagged = 0;
    for (int k = 0; k < draws; ++k) {
      Rng rng = Rng::stream(static_cast<std::uint64_t>(n), static_cast<std::uint64_t>(k));
      const Eigen::MatrixXd D = normal_draws(rng, n, L);
      const Eigen::VectorXd d = normal_draws(rng, 1, L).row(0).transpose();
      flagged += RetestNoise(D).change(d).p_value < 0.05 ? 1 : 0;
    }
    // Binomial sd at 5 % of 20,000 draws: 0.15 %; 4 sd either side.
    EXPECT_NEAR(flagged / static_cast<double>(draws), 0.05, 0.0062) << "n = " << n;
  }
}

TEST(RetestNoise, RefusesTooFewSubjectsAndALatentThatNeverChanges) {
  EXPECT_THROW(RetestNoise(Eigen::MatrixXd::Random(3, 3)), InputError);
  EXPECT_NO_THROW(RetestNoise(Eigen::MatrixXd::Random(4, 3)));
  Eigen::MatrixXd D = Eigen::MatrixXd::Random(20, 3);
  D.col(2).setZero();
  EXPECT_THROW(RetestNoise{D}, InputError);
  D(0, 2) = std::nan("");
  EXPECT_THROW(RetestNoise{D}, InputError);
}

}  // namespace
}  // namespace ledvae
