#include "analysis/stats/retest_noise.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>
#include <string>

#include "analysis/core/errors.h"
#include "analysis/core/parallel.h"
#include "analysis/core/random.h"
#include "analysis/stats/multivariate_t.h"

namespace ledvae {

namespace {

// d' Sigma^-1 d with the scale of the t fitted to the cohort: larger is more extreme.
double robust_distance(const Eigen::LLT<Eigen::MatrixXd>& scale, const Eigen::VectorXd& d) { return d.dot(scale.solve(d)); }

std::vector<double> bootstrap_null_scores(Eigen::Index n, Eigen::Index p, double nu, const RetestNoiseOptions& options) {
  std::vector<double> scores(static_cast<size_t>(options.bootstrap));
  parallel_for(options.bootstrap, options.threads, [&](long long b) {
    Rng rng = Rng::stream(options.seed, static_cast<std::uint64_t>(b));
    const Eigen::MatrixXd cohort = draw_centred_t(rng, n, p, nu);
    const Eigen::VectorXd d = draw_centred_t(rng, 1, p, nu).row(0).transpose();
    const CentredTFit fit = fit_centred_t(cohort);
    scores[static_cast<size_t>(b)] = robust_distance(Eigen::LLT<Eigen::MatrixXd>(fit.scale), d);
  });
  std::sort(scores.begin(), scores.end());
  return scores;
}

}  // namespace

RetestNoise::RetestNoise(const Eigen::MatrixXd& differences, const RetestNoiseOptions& options)
    : n_(static_cast<long>(differences.rows())), nu_(std::numeric_limits<double>::infinity()) {
  const Eigen::Index p = differences.cols();
  if (differences.rows() < p + 1)
    throw InputError("test-retest cohort: " + std::to_string(differences.rows()) + " subjects scanned twice for " + std::to_string(p) +
                     " latents; the noise covariance needs at least " + std::to_string(p + 1));
  if (!differences.allFinite()) throw InputError("test-retest cohort: a code difference is not a finite number");
  if (options.bootstrap < 0) throw UsageError("the number of bootstrap draws must be 0 or positive");
  const Eigen::MatrixXd S = differences.transpose() * differences / static_cast<double>(n_);
  sd_ = S.diagonal().cwiseSqrt();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(S, Eigen::EigenvaluesOnly);
  if (!(eig.eigenvalues().minCoeff() > 1e-12 * eig.eigenvalues().maxCoeff()))
    throw InputError("test-retest cohort: the covariance of the " + std::to_string(p) +
                     " latents' differences is singular (a latent, or a combination, that never changes between the two scans)");
  covariance_.compute(S);
  if (options.bootstrap == 0) return;
  const CentredTFit fit = fit_centred_t(differences);
  nu_ = fit.nu;
  tail_scale_ = fit.scale;
  tail_scale_llt_.compute(fit.scale);
  null_scores_ = bootstrap_null_scores(differences.rows(), p, nu_, options);
}

RetestNoise::Change RetestNoise::change(const Eigen::VectorXd& difference) const {
  Change c;
  const double p = static_cast<double>(difference.size()), n = static_cast<double>(n_);
  c.t2 = difference.dot(covariance_.solve(difference));
  c.f = c.t2 * (n - p + 1) / (p * n);
  c.p_gaussian = boost::math::cdf(boost::math::complement(boost::math::fisher_f(p, n - p + 1), c.f));
  c.z = difference.cwiseQuotient(sd_);
  c.half_width_95 = sd_ * boost::math::quantile(boost::math::complement(boost::math::students_t(n), 0.025));
  if (null_scores_.empty()) {
    c.p_heavy_tailed = std::nan("");
    c.p_value = c.p_gaussian;
  } else {
    const double score = robust_distance(tail_scale_llt_, difference);
    const auto at_least_as_extreme = null_scores_.end() - std::lower_bound(null_scores_.begin(), null_scores_.end(), score);
    c.p_heavy_tailed = static_cast<double>(1 + at_least_as_extreme) / static_cast<double>(null_scores_.size() + 1);
    c.p_value = std::max(c.p_gaussian, c.p_heavy_tailed);
    const double t_quantile = std::isinf(nu_) ? boost::math::quantile(boost::math::complement(boost::math::normal(), 0.025))
                                              : boost::math::quantile(boost::math::complement(boost::math::students_t(nu_), 0.025));
    c.half_width_95 = c.half_width_95.cwiseMax(tail_scale_.diagonal().cwiseSqrt() * t_quantile);
  }
  c.percentile = 100.0 * (1.0 - c.p_value);
  return c;
}

}  // namespace ledvae
