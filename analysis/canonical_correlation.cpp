#include "analysis/canonical_correlation.h"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>

#include "analysis/errors.h"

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
