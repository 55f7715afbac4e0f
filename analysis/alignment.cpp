#include "analysis/alignment.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>

namespace ledvae {

Alignment procrustes(const Vertices& source, const Vertices& reference, bool with_scale) {
  Alignment a;
  const Eigen::RowVector3d mx = source.colwise().mean(), my = reference.colwise().mean();
  const Eigen::MatrixXd X = source.rowwise() - mx, Y = reference.rowwise() - my;
  const double n = static_cast<double>(source.rows());
  const Eigen::Matrix3d cov = Y.transpose() * X / n;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1;
  a.rotation = svd.matrixU() * d * svd.matrixV().transpose();
  const double var_x = X.squaredNorm() / n;
  a.scale = with_scale && var_x > 0 ? (svd.singularValues().asDiagonal() * d).trace() / var_x : 1.0;
  a.translation = my - a.scale * (a.rotation * mx.transpose()).transpose();
  a.rms_before = std::sqrt((source - reference).rowwise().squaredNorm().mean());
  a.rms_after = std::sqrt((apply_alignment(a, source) - reference).rowwise().squaredNorm().mean());
  return a;
}

Vertices apply_alignment(const Alignment& a, const Vertices& source) {
  return ((a.scale * (source * a.rotation.transpose())).rowwise() + a.translation);
}

}  // namespace ledvae
