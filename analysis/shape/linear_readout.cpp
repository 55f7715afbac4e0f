#include "analysis/shape/linear_readout.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <Eigen/QR>
#include <string>

#include "analysis/core/errors.h"

namespace ledvae {

namespace {
Eigen::MatrixXd with_intercept(const Eigen::MatrixXd& z) {
  Eigen::MatrixXd out(z.rows(), z.cols() + 1);
  out.col(0).setOnes();
  out.rightCols(z.cols()) = z;
  return out;
}

double mean_vertex_norm(const Eigen::MatrixXd& shapes) {
  double total = 0;
  for (Eigen::Index m = 0; m < shapes.rows(); ++m) {
    double mesh = 0;
    for (Eigen::Index v = 0; v < shapes.cols() / 3; ++v) mesh += shapes.row(m).segment<3>(3 * v).norm();
    total += mesh / static_cast<double>(shapes.cols() / 3);
  }
  return total / static_cast<double>(shapes.rows());
}
}  // namespace

ReadoutError linear_readout(const Eigen::MatrixXd& zt, const Eigen::MatrixXd& dt, const Eigen::MatrixXd& zs,
                            const Eigen::MatrixXd& ds) {
  if (zt.rows() != dt.rows() || zs.rows() != ds.rows() || zt.cols() != zs.cols() || dt.cols() != ds.cols() ||
      dt.cols() % 3 != 0)
    throw InputError("linear read-out: feature and shape tables disagree in size");
  if (zt.rows() < zt.cols() + 1)
    throw InputError("linear read-out: " + std::to_string(zt.rows()) + " training meshes for " +
                     std::to_string(zt.cols()) + " features; at least features + 1 are needed");
  if (zs.rows() < 1) throw InputError("linear read-out: no test meshes");
  const Eigen::MatrixXd b = with_intercept(zt).colPivHouseholderQr().solve(dt);
  ReadoutError e;
  e.mean_vertex_error = mean_vertex_norm(with_intercept(zs) * b - ds);
  e.mean_distance_to_mean = mean_vertex_norm(ds);
  e.relative = e.mean_distance_to_mean > 0 ? e.mean_vertex_error / e.mean_distance_to_mean : 0;
  return e;
}

// Through the n x n Gram matrix of the centred training shapes (n is far below 3N).
PrincipalScores principal_scores(const Eigen::MatrixXd& dt, const Eigen::MatrixXd& ds, int components) {
  if (components < 1 || components > dt.rows() - 1)
    throw InputError("principal scores: " + std::to_string(components) + " components from " +
                     std::to_string(dt.rows()) + " training meshes");
  const Eigen::RowVectorXd centre = dt.colwise().mean();
  const Eigen::MatrixXd centred = dt.rowwise() - centre;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> gram(centred * centred.transpose());
  const Eigen::Index n = dt.rows();
  Eigen::MatrixXd axes(dt.cols(), components);  // unit principal axes, by decreasing variance
  for (int c = 0; c < components; ++c) {
    const double value = gram.eigenvalues()[n - 1 - c];
    axes.col(c) = centred.transpose() * gram.eigenvectors().col(n - 1 - c) / std::sqrt(std::max(value, 1e-300));
  }
  PrincipalScores s;
  s.train = centred * axes;
  s.test = (ds.rowwise() - centre) * axes;
  return s;
}

}  // namespace ledvae
