#include "analysis/stats/canonical_correlation.h"

#include <tuple>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/stats/f_tests.h"

namespace ledvae {

namespace {
Eigen::MatrixXd orthonormal_basis(const Eigen::MatrixXd& A, const char* name) {
  const Eigen::MatrixXd centred = A.rowwise() - A.colwise().mean();
  for (Eigen::Index c = 0; c < centred.cols(); ++c)
    if (centred.col(c).norm() == 0) throw InputError(std::string("canonical correlation: a column of ") + name + " is constant");
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(centred);
  if (qr.rank() < centred.cols()) throw InputError(std::string("canonical correlation: the columns of ") + name + " are collinear");
  return qr.householderQ() * Eigen::MatrixXd::Identity(centred.rows(), centred.cols());
}
}  // namespace

Eigen::VectorXd canonical_correlations(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y) {
  if (X.rows() != Y.rows()) throw std::invalid_argument("canonical_correlations: row counts differ");
  if (X.rows() <= std::max(X.cols(), Y.cols()))
    throw InputError("canonical correlation: " + std::to_string(X.rows()) + " observations for " +
                     std::to_string(X.cols()) + " and " + std::to_string(Y.cols()) + " variables");
  const Eigen::MatrixXd qx = orthonormal_basis(X, "X"), qy = orthonormal_basis(Y, "Y");
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(qx.transpose() * qy);
  return svd.singularValues().cwiseMin(1.0);
}

double pearson_correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::VectorXd x = a.array() - a.mean(), y = b.array() - b.mean();
  const double d = x.norm() * y.norm();
  return d > 0 ? x.dot(y) / d : 0.0;
}

}  // namespace ledvae

namespace ledvae {

std::vector<CanonicalDimensionTest> canonical_correlation_tests(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y,
                                                                int removed_df) {
  const Eigen::VectorXd r = canonical_correlations(X, Y);
  const double p = static_cast<double>(X.cols()), q = static_cast<double>(Y.cols());
  const double n = static_cast<double>(X.rows()) - removed_df;
  std::vector<CanonicalDimensionTest> tests(static_cast<size_t>(r.size()));
  for (Eigen::Index k = 0; k < r.size(); ++k) {
    CanonicalDimensionTest& t = tests[static_cast<size_t>(k)];
    t.correlation = r[k];
    for (Eigen::Index i = k; i < r.size(); ++i) t.wilks *= 1 - r[i] * r[i];
    // Rao's F with the roles of candisc: p_k, q_k and error df n - 1 - q_k - k (so that
    // (v - (p_k - q_k + 1)/2) = n - 3/2 - (p + q)/2).
    const double pk = p - static_cast<double>(k), qk = q - static_cast<double>(k);
    const double v = n - 1.5 - (p + q) / 2 + (pk - qk + 1) / 2;
    const RaoF f = rao_f(t.wilks, pk, qk, v);
    std::tie(t.f, t.df1, t.df2, t.p_value) = std::tie(f.f, f.df1, f.df2, f.p_value);
  }
  return tests;
}

}  // namespace ledvae
