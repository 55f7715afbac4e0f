#include "analysis/stats/multivariate_normality.h"

#include <Eigen/Cholesky>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/lognormal.hpp>
#include <cmath>
#include <string>

#include "analysis/core/errors.h"
#include "analysis/stats/moments.h"

namespace ledvae {

namespace {

// Rows of X centred and whitened by the divisor-n covariance: d_jk = W.row(j) . W.row(k).
Eigen::MatrixXd whitened_rows(const Eigen::MatrixXd& X, const char* test) {
  const Eigen::Index n = X.rows(), p = X.cols();
  if (n <= p)
    throw InputError(std::string(test) + ": needs more observations (" + std::to_string(n) + ") than variables (" + std::to_string(p) + ")");
  for (Eigen::Index c = 0; c < p; ++c) require_testable(X.col(c), 3, std::string(test) + ", variable " + std::to_string(c + 1));
  const Eigen::MatrixXd centred = X.rowwise() - X.colwise().mean();
  const Eigen::MatrixXd S = centred.transpose() * centred / static_cast<double>(n);
  Eigen::LLT<Eigen::MatrixXd> llt(S);
  const double scale = S.diagonal().maxCoeff();
  if (llt.info() != Eigen::Success || llt.matrixL().toDenseMatrix().diagonal().minCoeff() < 1e-7 * std::sqrt(scale))
    throw InputError(std::string(test) + ": the covariance of the " + std::to_string(p) + " variables is singular (collinear columns)");
  // W = centred L^-T so that W W' = centred S^-1 centred'.
  return llt.matrixL().solve(centred.transpose()).transpose();
}

}  // namespace

MardiaResult mardia(const Eigen::MatrixXd& X) {
  const Eigen::MatrixXd W = whitened_rows(X, "Mardia test");
  const double n = static_cast<double>(X.rows()), p = static_cast<double>(X.cols());
  const Eigen::MatrixXd D = W * W.transpose();
  MardiaResult r;
  r.skewness = D.array().cube().sum() / (n * n);
  r.kurtosis = D.diagonal().array().square().mean();
  // Below 20 observations the skewness statistic gets Mardia's small-sample factor k (as R MVN::mardia):
  // k = (p + 1)(n + 1)(n + 3) / (n ((n + 1)(p + 1) - 6)).
  const double k = n < 20 ? (p + 1) * (n + 1) * (n + 3) / (n * ((n + 1) * (p + 1) - 6)) : 1.0;
  r.small_sample = n < 20;
  r.skewness_statistic = n * k * r.skewness / 6.0;
  r.skewness_df = p * (p + 1) * (p + 2) / 6.0;
  r.skewness_p = boost::math::cdf(boost::math::complement(boost::math::chi_squared(r.skewness_df), r.skewness_statistic));
  r.kurtosis_z = (r.kurtosis - p * (p + 2)) * std::sqrt(n / (8 * p * (p + 2)));
  r.kurtosis_p = std::erfc(std::fabs(r.kurtosis_z) / std::sqrt(2.0));
  return r;
}

HenzeZirklerResult henze_zirkler(const Eigen::MatrixXd& X) {
  const Eigen::MatrixXd W = whitened_rows(X, "Henze-Zirkler test");
  const double n = static_cast<double>(X.rows()), p = static_cast<double>(X.cols());
  const Eigen::VectorXd dj = W.rowwise().squaredNorm();
  const Eigen::MatrixXd G = W * W.transpose();
  const double b = std::pow((2 * p + 1) / 4.0, 1 / (p + 4)) * std::pow(n, 1 / (p + 4)) / std::sqrt(2.0);
  const double b2 = b * b;
  double pair_sum = 0;  // sum over j, k of exp(-b^2/2 * |w_j - w_k|^2)
  for (Eigen::Index j = 0; j < W.rows(); ++j)
    for (Eigen::Index k = 0; k < W.rows(); ++k) pair_sum += std::exp(-0.5 * b2 * (dj[j] + dj[k] - 2 * G(j, k)));
  const double single_sum = (-(b2 / (2 * (1 + b2))) * dj.array()).exp().sum();
  HenzeZirklerResult r;
  r.statistic = n * (pair_sum / (n * n) - 2 * std::pow(1 + b2, -p / 2) * single_sum / n + std::pow(1 + 2 * b2, -p / 2));
  const double a = 1 + 2 * b2, wb = (1 + b2) * (1 + 3 * b2), b4 = b2 * b2, b8 = b4 * b4;
  const double mu = 1 - std::pow(a, -p / 2) * (1 + p * b2 / a + p * (p + 2) * b4 / (2 * a * a));
  const double si2 = 2 * std::pow(1 + 4 * b2, -p / 2) +
                     2 * std::pow(a, -p) * (1 + 2 * p * b4 / (a * a) + 3 * p * (p + 2) * b8 / (4 * std::pow(a, 4))) -
                     4 * std::pow(wb, -p / 2) * (1 + 3 * p * b4 / (2 * wb) + p * (p + 2) * b8 / (2 * wb * wb));
  const double log_mu = std::log(std::sqrt(mu * mu * mu * mu / (si2 + mu * mu)));
  const double log_sigma = std::sqrt(std::log((si2 + mu * mu) / (mu * mu)));
  r.p_value = r.statistic <= 0 ? 1.0
                               : boost::math::cdf(boost::math::complement(boost::math::lognormal(log_mu, log_sigma), r.statistic));
  return r;
}

}  // namespace ledvae
