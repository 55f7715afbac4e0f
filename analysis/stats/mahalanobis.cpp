#include "analysis/stats/mahalanobis.h"

#include <Eigen/Eigenvalues>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/fisher_f.hpp>
#include <cmath>
#include <string>

#include "analysis/core/errors.h"
#include "analysis/stats/moments.h"
#include "analysis/stats/multiplicity.h"

namespace ledvae {

ReferenceCohort::ReferenceCohort(const Eigen::MatrixXd& codes) : n_(static_cast<long>(codes.rows())) {
  const Eigen::Index p = codes.cols();
  if (codes.rows() <= p)
    throw InputError("reference cohort: " + std::to_string(codes.rows()) + " subjects for " + std::to_string(p) +
                     " latents; a Mahalanobis distance needs more subjects than latents");
  for (Eigen::Index c = 0; c < p; ++c) require_testable(codes.col(c), 2, "reference cohort, latent " + std::to_string(c + 1));
  mean_ = codes.colwise().mean().transpose();
  const Eigen::MatrixXd centred = codes.rowwise() - mean_.transpose();
  const Eigen::MatrixXd S = centred.transpose() * centred / static_cast<double>(n_ - 1);
  sd_ = S.diagonal().cwiseSqrt();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(S, Eigen::EigenvaluesOnly);
  if (eig.eigenvalues().minCoeff() <= 1e-10 * eig.eigenvalues().maxCoeff())
    throw InputError("reference cohort: the covariance of the " + std::to_string(p) + " latents is singular");
  covariance_.compute(S);
}

ReferenceCohort::Deviation ReferenceCohort::deviation(const Eigen::VectorXd& x) const {
  Deviation d;
  const Eigen::VectorXd diff = x - mean_;
  d.d2 = diff.dot(covariance_.solve(diff));
  d.distance = std::sqrt(d.d2);
  const double p = static_cast<double>(x.size()), n = static_cast<double>(n_);
  d.chi2_percentile = 100.0 * boost::math::cdf(boost::math::chi_squared(p), d.d2);
  const boost::math::fisher_f f(p, n - p);
  const double statistic = d.d2 * n * (n - p) / (p * (n * n - 1));
  d.f_percentile = 100.0 * boost::math::cdf(f, statistic);
  d.p_value = boost::math::cdf(boost::math::complement(f, statistic));
  d.z = diff.cwiseQuotient(sd_);
  return d;
}

RegionFlags flag_deviating_regions(const Eigen::VectorXd& p_values, double alpha) {
  RegionFlags flags;
  flags.holm_p = adjust_p_values(p_values, Adjustment::Holm);
  for (Eigen::Index r = 0; r < flags.holm_p.size(); ++r) {
    flags.deviates.push_back(flags.holm_p[r] < alpha);
    flags.any = flags.any || flags.deviates.back();
  }
  return flags;
}

}  // namespace ledvae
