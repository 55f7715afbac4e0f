#include "analysis/stats/multivariate_t.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <string>

#include "analysis/core/errors.h"

namespace ledvae {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxIterations = 500;
constexpr double kTolerance = 1e-9;  // largest change of Sigma relative to its largest entry

// q_i = x_i' Sigma^-1 x_i for every row, and log |Sigma|; false when Sigma is not positive definite.
bool mahalanobis_rows(const Eigen::MatrixXd& x, const Eigen::MatrixXd& scale, Eigen::VectorXd& q, double& log_det) {
  const Eigen::LLT<Eigen::MatrixXd> llt(scale);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::MatrixXd whitened = llt.matrixL().solve(x.transpose());
  q = whitened.colwise().squaredNorm().transpose();
  log_det = 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
  return std::isfinite(log_det);
}

double log_likelihood(const Eigen::VectorXd& q, double log_det, double p, double nu) {
  const double n = static_cast<double>(q.size());
  if (std::isinf(nu)) return -0.5 * n * p * std::log(2.0 * kPi) - 0.5 * n * log_det - 0.5 * q.sum();
  return n * (std::lgamma(0.5 * (nu + p)) - std::lgamma(0.5 * nu) - 0.5 * p * std::log(nu * kPi)) - 0.5 * n * log_det -
         0.5 * (nu + p) * (q.array() / nu).log1p().sum();
}

// EM from `start`.
CentredTFit fit_from(const Eigen::MatrixXd& x, double nu, Eigen::MatrixXd start) {
  const double p = static_cast<double>(x.cols());
  CentredTFit fit;
  fit.nu = nu;
  fit.scale = std::move(start);
  Eigen::VectorXd q;
  double log_det = 0;
  if (!mahalanobis_rows(x, fit.scale, q, log_det)) return fit;
  if (!std::isinf(nu)) {
    for (int it = 0; it < kMaxIterations; ++it) {
      const Eigen::VectorXd w = (nu + p) / (nu + q.array());
      const Eigen::MatrixXd weighted = x.array().colwise() * w.array().sqrt();
      // Divided by sum w rather than n (parameter-expanded EM): at the maximum sum w = n (trace of the
      // fixed point: sum w q = n p, and w (nu + q) = nu + p), so the same fixed point, reached in far fewer steps.
      Eigen::MatrixXd next = weighted.transpose() * weighted / w.sum();
      const double step = (next - fit.scale).cwiseAbs().maxCoeff() / next.cwiseAbs().maxCoeff();
      fit.scale = std::move(next);
      if (!mahalanobis_rows(x, fit.scale, q, log_det)) return fit;
      if (step < kTolerance) break;
    }
  }
  fit.log_likelihood = log_likelihood(q, log_det, p, nu);
  return fit;
}

}  // namespace

CentredTFit fit_centred_t(const Eigen::MatrixXd& x, double nu) { return fit_from(x, nu, x.transpose() * x / static_cast<double>(x.rows())); }

CentredTFit fit_centred_t(const Eigen::MatrixXd& x) {
  // From the lightest tail to the heaviest, each EM started at the last one's Sigma (the nearest).
  const Eigen::MatrixXd second_moment = x.transpose() * x / static_cast<double>(x.rows());
  Eigen::MatrixXd start = second_moment;
  CentredTFit best;
  for (auto nu = kTailDegreesOfFreedom.rbegin(); nu != kTailDegreesOfFreedom.rend(); ++nu) {
    CentredTFit fit = fit_from(x, *nu, start);
    start = std::isfinite(fit.log_likelihood) ? fit.scale : second_moment;
    if (fit.log_likelihood > best.log_likelihood) best = std::move(fit);
  }
  if (!std::isfinite(best.log_likelihood)) throw InputError("multivariate t fit: the draws' second moment matrix is singular");
  return best;
}

Eigen::MatrixXd draw_centred_t(Rng& rng, Eigen::Index n, Eigen::Index p, double nu) {
  if (!std::isinf(nu) && (nu < 1 || nu != std::floor(nu))) throw InputError("t draws need whole degrees of freedom, not " + std::to_string(nu));
  Eigen::MatrixXd x(n, p);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < p; ++j) x(i, j) = rng.normal();
    if (std::isinf(nu)) continue;
    double chi2 = 0;
    for (int k = 0; k < static_cast<int>(nu); ++k) {
      const double z = rng.normal();
      chi2 += z * z;
    }
    x.row(i) /= std::sqrt(chi2 / nu);
  }
  return x;
}

}  // namespace ledvae
