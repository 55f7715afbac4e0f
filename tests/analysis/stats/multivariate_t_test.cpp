#include "analysis/stats/multivariate_t.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"

namespace ledvae {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The log-likelihood of one latent's draws under sigma * t_nu, from Boost's density.
double t_log_likelihood(const Eigen::VectorXd& x, double sigma, double nu) {
  const boost::math::students_t t(nu);
  double ll = 0;
  for (double v : x) ll += std::log(boost::math::pdf(t, v / sigma)) - std::log(sigma);
  return ll;
}

TEST(CentredT, AtInfinityItIsTheNormalWithTheSecondMomentMatrix) {
  Rng rng(1);
  const Eigen::MatrixXd x = draw_centred_t(rng, 25, 2, kInf);
  const CentredTFit fit = fit_centred_t(x, kInf);
  const Eigen::Matrix2d S = x.transpose() * x / 25.0;
  EXPECT_LT((fit.scale - S).cwiseAbs().maxCoeff(), 1e-15);
  // Sum of the bivariate normal log densities, written out.
  const double det = S(0, 0) * S(1, 1) - S(0, 1) * S(1, 0);
  double ll = 0;
  for (Eigen::Index i = 0; i < 25; ++i) {
    const double a = x(i, 0), b = x(i, 1), q = (S(1, 1) * a * a - 2 * S(0, 1) * a * b + S(0, 0) * b * b) / det;
    ll += -std::log(2 * M_PI) - 0.5 * std::log(det) - 0.5 * q;
  }
  EXPECT_NEAR(fit.log_likelihood, ll, 1e-9);
}

// One latent at nu = 3: the likelihood is Boost's t density, and EM's sigma is its maximum.
TEST(CentredT, EmFindsTheMaximumOfTheTLikelihood) {
  Rng rng(2);
  const Eigen::VectorXd x = draw_centred_t(rng, 50, 1, 3).col(0) * 0.7;
  const CentredTFit fit = fit_centred_t(x, 3);
  const double sigma = std::sqrt(fit.scale(0, 0));
  EXPECT_NEAR(fit.log_likelihood, t_log_likelihood(x, sigma, 3), 1e-9);
  for (double factor : {0.999, 1.001, 0.98, 1.02}) EXPECT_LT(t_log_likelihood(x, sigma * factor, 3), fit.log_likelihood);
}

// Three latents: Sigma is EM's fixed point, Sigma = sum w_i x_i x_i' / n with w_i = (nu + p) / (nu + x_i' Sigma^-1 x_i).
TEST(CentredT, SigmaIsTheFixedPointOfTheWeightedSecondMoment) {
  Rng rng(3);
  Eigen::Matrix3d L;
  L << 1, 0, 0, 0.5, 0.8, 0, -0.3, 0.4, 0.6;
  const Eigen::MatrixXd x = draw_centred_t(rng, 80, 3, 5) * L.transpose();
  const CentredTFit fit = fit_centred_t(x, 5);
  const Eigen::LLT<Eigen::MatrixXd> llt(fit.scale);
  Eigen::Matrix3d next = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    const Eigen::Vector3d xi = x.row(i).transpose();
    next += (5.0 + 3.0) / (5.0 + xi.dot(llt.solve(xi))) * xi * xi.transpose() / 80.0;
  }
  EXPECT_LT((next - fit.scale).cwiseAbs().maxCoeff(), 1e-9);
}

// Large samples: the profile likelihood picks the tail the draws have, and Sigma converges to the truth.
TEST(CentredT, ProfileLikelihoodFindsTheTailOfLargeSamples) {
  Eigen::Matrix3d L;
  L << 1, 0, 0, 0.5, 0.8, 0, -0.3, 0.4, 0.6;
  const Eigen::Matrix3d sigma = L * L.transpose();
  for (double nu : {1.0, 3.0, 8.0}) {
    Rng rng(static_cast<std::uint64_t>(nu * 10));
    const CentredTFit fit = fit_centred_t(draw_centred_t(rng, 6000, 3, nu) * L.transpose());
    EXPECT_EQ(fit.nu, nu);
    EXPECT_LT((fit.scale - sigma).cwiseAbs().maxCoeff(), 0.06) << "nu " << nu;
  }
  Rng rng(4);
  EXPECT_GE(fit_centred_t(draw_centred_t(rng, 6000, 3, kInf)).nu, 30);
}

// The draws' tails are t's: P(|x| > 2) for t_3 is 0.1393 (two Boost tails); 40,000 draws, sd 0.0017.
TEST(CentredT, DrawsHaveTheTTail) {
  Rng rng(6);
  const Eigen::VectorXd x = draw_centred_t(rng, 40000, 1, 3).col(0);
  const double beyond = (x.array().abs() > 2).cast<double>().mean();
  EXPECT_NEAR(beyond, 2 * boost::math::cdf(boost::math::complement(boost::math::students_t(3), 2.0)), 0.007);
  EXPECT_THROW(draw_centred_t(rng, 3, 1, 2.5), InputError);
}

}  // namespace
}  // namespace ledvae
