#include "analysis/stats/retest_noise.h"

#include <Eigen/Eigenvalues>
#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <string>

#include "analysis/core/errors.h"

namespace ledvae {

RetestNoise::RetestNoise(const Eigen::MatrixXd& differences) : n_(static_cast<long>(differences.rows())) {
  const Eigen::Index p = differences.cols();
  if (differences.rows() < p + 1)
    throw InputError("test-retest cohort: " + std::to_string(differences.rows()) + " subjects scanned twice for " + std::to_string(p) +
                     " latents; the noise covariance needs at least " + std::to_string(p + 1));
  if (!differences.allFinite()) throw InputError("test-retest cohort: a code difference is not a finite number");
  const Eigen::MatrixXd S = differences.transpose() * differences / static_cast<double>(n_);
  sd_ = S.diagonal().cwiseSqrt();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(S, Eigen::EigenvaluesOnly);
  if (!(eig.eigenvalues().minCoeff() > 1e-12 * eig.eigenvalues().maxCoeff()))
    throw InputError("test-retest cohort: the covariance of the " + std::to_string(p) +
                     " latents' differences is singular (a latent, or a combination, that never changes between the two scans)");
  covariance_.compute(S);
}

RetestNoise::Change RetestNoise::change(const Eigen::VectorXd& difference) const {
  Change c;
  const double p = static_cast<double>(difference.size()), n = static_cast<double>(n_);
  c.t2 = difference.dot(covariance_.solve(difference));
  c.f = c.t2 * (n - p + 1) / (p * n);
  const boost::math::fisher_f f(p, n - p + 1);
  c.p_value = boost::math::cdf(boost::math::complement(f, c.f));
  c.percentile = 100.0 * boost::math::cdf(f, c.f);
  c.z = difference.cwiseQuotient(sd_);
  c.half_width_95 = sd_ * boost::math::quantile(boost::math::complement(boost::math::students_t(n), 0.025));
  return c;
}

}  // namespace ledvae
