#include "analysis/geometry/alignment.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>

#include "analysis/core/enum_names.h"
#include "analysis/core/errors.h"

namespace ledvae {

Alignment procrustes(const Vertices& source, const Vertices& reference, bool with_scale) {
  // Eigen::umeyama is Umeyama (1991): the least-squares similarity (or, without scale, the Kabsch
  // rotation) with the reflection case handled; it takes points as columns.
  const Eigen::Matrix4d T = Eigen::umeyama(source.transpose(), reference.transpose(), with_scale);
  Alignment a;
  const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
  a.scale = with_scale ? std::cbrt(sR.determinant()) : 1.0;
  a.rotation = sR / a.scale;
  a.translation = T.topRightCorner<3, 1>().transpose();
  a.rms_before = std::sqrt((source - reference).rowwise().squaredNorm().mean());
  a.rms_after = std::sqrt((apply_alignment(a, source) - reference).rowwise().squaredNorm().mean());
  return a;
}

Alignment weighted_procrustes(const Vertices& source, const Vertices& reference, const Eigen::VectorXd& weights,
                              bool with_scale) {
  // Umeyama (1991) with weights: centre both sets on their weighted centroids, R from the SVD of
  // the weighted cross-covariance with the reflection removed, s = tr(D S) / var(source).
  const double total = weights.sum();
  if (!(total > 0)) throw InputError("weighted Procrustes: the weights sum to zero (no pairs to align)");
  const Eigen::VectorXd w = weights / total;
  const Eigen::RowVector3d source_centre = w.transpose() * source, reference_centre = w.transpose() * reference;
  const Vertices x = source.rowwise() - source_centre, y = reference.rowwise() - reference_centre;
  const Eigen::Matrix3d covariance = y.transpose() * w.asDiagonal() * x;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d sign = Eigen::Vector3d::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) sign[2] = -1;
  Alignment a;
  a.rotation = svd.matrixU() * sign.asDiagonal() * svd.matrixV().transpose();
  const double variance = (w.array() * x.rowwise().squaredNorm().array()).sum();
  a.scale = with_scale && variance > 0 ? svd.singularValues().dot(sign) / variance : 1.0;
  a.translation = reference_centre - a.scale * source_centre * a.rotation.transpose();
  a.rms_before = std::sqrt((w.array() * (source - reference).rowwise().squaredNorm().array()).sum());
  a.rms_after = std::sqrt((w.array() * (apply_alignment(a, source) - reference).rowwise().squaredNorm().array()).sum());
  return a;
}

Alignment compose(const Alignment& outer, const Alignment& inner) {
  Alignment a;
  a.scale = outer.scale * inner.scale;
  a.rotation = outer.rotation * inner.rotation;
  a.translation = outer.scale * inner.translation * outer.rotation.transpose() + outer.translation;
  return a;
}

Alignment inverse(const Alignment& a) {
  Alignment b;
  b.scale = 1.0 / a.scale;
  b.rotation = a.rotation.transpose();
  b.translation = -b.scale * a.translation * b.rotation.transpose();
  return b;
}

constexpr EnumName<AlignMode> kAlignModeNames[] = {
    {AlignMode::None, "none"}, {AlignMode::Rigid, "rigid"}, {AlignMode::Similarity, "similarity"}};

AlignMode parse_align_mode(const std::string& text) { return parse_enum(kAlignModeNames, text, "--align"); }
const char* align_mode_name(AlignMode mode) { return enum_name(kAlignModeNames, mode); }

double vertex_spread(const Vertices& v) {
  // The centroid evaluated once: inside the reduction Eigen would recompute it for every row (quadratic:
  // 0.65 s for 20,000 vertices, seconds for a camera's scan).
  const Eigen::RowVector3d centroid = v.colwise().mean();
  return std::sqrt((v.rowwise() - centroid).rowwise().squaredNorm().mean());
}

Vertices apply_alignment(const Alignment& a, const Vertices& source) {
  return ((a.scale * (source * a.rotation.transpose())).rowwise() + a.translation);
}

}  // namespace ledvae
