#include "analysis/stats/association.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>

#include "analysis/core/errors.h"

namespace ledvae {

namespace {
Eigen::MatrixXd orthonormal_columns(const Eigen::MatrixXd& A, const std::string& what) {
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  qr.setThreshold(1e-10);
  if (qr.rank() < A.cols())
    throw InputError(what + ": the columns are collinear after removing the covariates (rank " + std::to_string(qr.rank()) +
                     " of " + std::to_string(A.cols()) + ")");
  return qr.householderQ() * Eigen::MatrixXd::Identity(A.rows(), A.cols());
}
}  // namespace

RegionAssociation::RegionAssociation(const std::vector<Eigen::MatrixXd>& region_codes, const std::vector<std::string>& names,
                                     const Eigen::MatrixXd& covariates)
    : covariate_basis_(orthonormal_columns(covariates, "covariates")) {
  for (size_t w = 0; w < region_codes.size(); ++w) bases_.push_back(orthonormal_columns(residualise(region_codes[w]), "region '" + names[w] + "'"));
}

Eigen::MatrixXd RegionAssociation::residualise(const Eigen::MatrixXd& A) const {
  return A - covariate_basis_ * (covariate_basis_.transpose() * A);
}

Eigen::MatrixXd RegionAssociation::r2(Eigen::MatrixXd G) const {
  const Eigen::Index n = G.rows();
  for (Eigen::Index k = 0; k < G.cols(); ++k) {
    double sum = 0;
    long present = 0;
    for (Eigen::Index i = 0; i < n; ++i)
      if (!std::isnan(G(i, k))) {
        sum += G(i, k);
        ++present;
      }
    const double mean = present ? sum / static_cast<double>(present) : 0.0;
    for (Eigen::Index i = 0; i < n; ++i)
      if (std::isnan(G(i, k))) G(i, k) = mean;
  }
  const Eigen::MatrixXd Gr = residualise(G);
  const Eigen::RowVectorXd norms = Gr.colwise().squaredNorm();
  const double tiny = 1e-20 * static_cast<double>(n);
  Eigen::MatrixXd out(static_cast<Eigen::Index>(bases_.size()), G.cols());
  for (size_t w = 0; w < bases_.size(); ++w) {
    const Eigen::RowVectorXd explained = (bases_[w].transpose() * Gr).colwise().squaredNorm();
    for (Eigen::Index k = 0; k < G.cols(); ++k)
      out(static_cast<Eigen::Index>(w), k) = norms[k] > tiny ? std::min(1.0, explained[k] / norms[k]) : std::nan("");
  }
  return out;
}

}  // namespace ledvae
