#include "analysis/stats/retest_noise.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"
#include "analysis/stats/multivariate_t.h"

namespace ledvae {
namespace {

const RetestNoiseOptions kNormalOnly{0};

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
  const RetestNoise noise(D, kNormalOnly);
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
  const RetestNoise noise(D, kNormalOnly);
  const Eigen::Vector2d d(0.8, -1.1);
  const Eigen::MatrixXd S = D.transpose() * D / 9.0;
  const double t2 = d.dot(S.ldlt().solve(d)), f = t2 * 8 / (2 * 9);
  const RetestNoise::Change c = noise.change(d);
  EXPECT_NEAR(c.t2, t2, 1e-10);
  EXPECT_NEAR(c.p_value, std::pow(1 + 2 * f / 8, -4.0), 1e-12);
  EXPECT_NEAR(c.percentile, 100 * (1 - c.p_value), 1e-9);
  EXPECT_NEAR(noise.change(Eigen::Vector2d::Zero()).p_value, 1.0, 1e-15);
}

// The normal test alone: a no-change pair of scans is flagged at the nominal rate for any noise covariance
// and any cohort size, the small ones included (a fresh cohort and a fresh pair each draw).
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
      flagged += RetestNoise(D, kNormalOnly).change(d).p_value < 0.05 ? 1 : 0;
    }
    // Binomial sd at 5 % of 20,000 draws: 0.15 %; 4 sd either side.
    EXPECT_NEAR(flagged / static_cast<double>(draws), 0.05, 0.0062) << "n = " << n;
  }
}

Eigen::MatrixXd t_draws(Rng& rng, Eigen::Index rows, const Eigen::MatrixXd& L, double nu) { return draw_centred_t(rng, rows, L.rows(), nu) * L.transpose(); }

Eigen::MatrixXd correlated_factor() {
  Eigen::Matrix3d L;
  L << 1, 0, 0, 0.5, 0.8, 0, -0.3, 0.4, 0.6;
  return L;
}

// Under AddressSanitizer the bootstrap runs about 20 times slower: there a tenth of the cohorts exercises the
// code for memory errors and the rates, which need all of them, are asserted by the release build.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kUnderAsan = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kUnderAsan = true;
#else
constexpr bool kUnderAsan = false;
#endif
#else
constexpr bool kUnderAsan = false;
#endif
constexpr int kCohorts = kUnderAsan ? 60 : 600;

struct Rates {
  double combined = 0, normal = 0;
};

// Fresh cohorts of n and fresh pairs, no change, the noise t_nu (nu = infinity: normal); the bootstrap
// has its own seed per cohort.
Rates no_change_rates(int n, double nu, int cohorts, int bootstrap) {
  const Eigen::MatrixXd L = correlated_factor();
  int combined = 0, normal = 0;
  for (int k = 0; k < cohorts; ++k) {
    Rng rng = Rng::stream(1000 + static_cast<std::uint64_t>(n), static_cast<std::uint64_t>(k));
    const Eigen::MatrixXd D = t_draws(rng, n, L, nu);
    const Eigen::VectorXd d = t_draws(rng, 1, L, nu).row(0).transpose();
    const RetestNoise::Change c = RetestNoise(D, RetestNoiseOptions{bootstrap, static_cast<std::uint64_t>(k), 2}).change(d);
    combined += c.p_value < 0.05 ? 1 : 0;
    normal += c.p_gaussian < 0.05 ? 1 : 0;
  }
  return {combined / static_cast<double>(cohorts), normal / static_cast<double>(cohorts)};
}

// Registration noise has a heavy tail. Under multivariate t_3 noise the normal test alone rejects far more
// often than 5 %; the combined test stays at or below it. 600 cohorts: binomial sd at 5 % is 0.89 %.
TEST(RetestNoise, HeavyTailedNoChangeIsFlaggedAtMostAtTheNominalRate) {
  const Rates t3 = no_change_rates(60, 3, kCohorts, 400);
  if (kUnderAsan) GTEST_SKIP() << "rates asserted in the release build";
  std::printf("t_3 noise, n = 60: combined test %.1f %%, normal test %.1f %% at 5 %%\n", 100 * t3.combined, 100 * t3.normal);
  EXPECT_GT(t3.normal, 0.05 + 2.5 * 0.0089) << "the normal test on t_3 noise (the failure this test guards against)";
  EXPECT_LT(t3.combined, 0.05 + 2.5 * 0.0089);
  EXPECT_GT(t3.combined, 0.015) << "so conservative that it would miss changes";
}

TEST(RetestNoise, NormalNoChangeIsFlaggedAtTheNominalRateByTheCombinedTest) {
  const Rates normal = no_change_rates(30, std::numeric_limits<double>::infinity(), kCohorts, 400);
  if (kUnderAsan) GTEST_SKIP() << "rates asserted in the release build";
  std::printf("normal noise, n = 30: combined test %.1f %%, normal test %.1f %% at 5 %%\n", 100 * normal.combined, 100 * normal.normal);
  EXPECT_NEAR(normal.normal, 0.05, 2.5 * 0.0089);
  EXPECT_LT(normal.combined, 0.05 + 2.5 * 0.0089);
  EXPECT_GT(normal.combined, 0.025);
}

// The bootstrap p needs no Sigma: the t fit is affine equivariant, so transforming the cohort and the
// pair by any invertible A changes neither nu nor p. The same seed gives the same p on 1 or 3 threads.
TEST(RetestNoise, HeavyTailedTestIsAffineInvariantAndDeterministic) {
  Rng rng(5);
  const Eigen::MatrixXd L = correlated_factor();
  const Eigen::MatrixXd D = t_draws(rng, 40, L, 3);
  const Eigen::Vector3d d(2.0, -1.0, 0.5);
  Eigen::Matrix3d A;
  A << 2, 0.3, 0, -1, 1, 0.5, 0.2, 0, 3;
  const RetestNoise one(D, {500, 9, 1}), three(D, {500, 9, 3}), moved(D * A.transpose(), {500, 9, 2});
  const RetestNoise::Change a = one.change(d), b = three.change(d), c = moved.change(A * d);
  EXPECT_EQ(a.p_heavy_tailed, b.p_heavy_tailed);
  EXPECT_EQ(one.tail_nu(), moved.tail_nu());
  EXPECT_EQ(a.p_heavy_tailed, c.p_heavy_tailed);
  EXPECT_NEAR(a.p_gaussian, c.p_gaussian, 1e-10);
  EXPECT_EQ(a.p_value, std::max(a.p_gaussian, a.p_heavy_tailed));
  EXPECT_NEAR(a.percentile, 100 * (1 - a.p_value), 1e-9);
  // The smallest p 500 draws can give is 1 / 501.
  const double far = one.change(Eigen::Vector3d(40, 40, -40)).p_heavy_tailed;
  EXPECT_GE(far, 1.0 / 501);
  EXPECT_LT(far, 0.01);
  EXPECT_TRUE(std::isnan(RetestNoise(D, kNormalOnly).change(d).p_heavy_tailed));
}

// A change far beyond t_3 noise is still found.
TEST(RetestNoise, HeavyTailedTestFindsAChangeBeyondTheNoise) {
  const Eigen::MatrixXd L = correlated_factor();
  int found = 0;
  for (int k = 0; k < 40; ++k) {
    Rng rng = Rng::stream(77, static_cast<std::uint64_t>(k));
    const Eigen::MatrixXd D = t_draws(rng, 60, L, 3);
    // Six noise scales (the scale of t_3, sd sqrt(3) of them) along the first latent.
    const Eigen::VectorXd d = t_draws(rng, 1, L, 3).row(0).transpose() + Eigen::Vector3d(6, 0, 0);
    found += RetestNoise(D, {400, static_cast<std::uint64_t>(k), 2}).change(d).p_value < 0.05 ? 1 : 0;
  }
  EXPECT_GE(found, 30);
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
