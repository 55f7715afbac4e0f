#include "analysis/geometry/rigid_registration.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "analysis/core/errors.h"

namespace ledvae {

namespace {

// Principal axes (columns, decreasing variance) of the rows about their centroid.
Eigen::Matrix3d principal_axes(const Vertices& v) {
  const Vertices centred = v.rowwise() - v.colwise().mean();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(centred.transpose() * centred);
  Eigen::Matrix3d axes = eig.eigenvectors().rowwise().reverse();
  if (axes.determinant() < 0) axes.col(2) *= -1;
  return axes;
}

}  // namespace

Vertices select_rows(const Vertices& m, const Eigen::VectorXi& rows) {
  if (m.rows() == 0) return m;
  Vertices out(rows.size(), 3);
  for (Eigen::Index k = 0; k < rows.size(); ++k) out.row(k) = m.row(rows[k]);
  return out;
}

Eigen::VectorXi even_subsample(Eigen::Index rows, int count) {
  const Eigen::Index stride = count <= 0 || rows <= count ? 1 : (rows + count - 1) / count;
  Eigen::VectorXi out((rows + stride - 1) / stride);
  for (Eigen::Index k = 0; k < out.size(); ++k) out[k] = static_cast<int>(k * stride);
  return out;
}

namespace {

// One linearised point-to-plane step: the small motion x -> (1 + sigma) exp([omega]x) (x - c) + c + tau
// minimising sum_i w_i ((x_i' - q_i) . n_i)^2, about the weighted centroid c of the moved points
// (which keeps the 7 x 7 system well conditioned), with a little damping for directions the surface
// does not constrain (a sphere's rotations).
Alignment point_to_plane_step(const Vertices& moved, const Vertices& targets, const Vertices& target_normals,
                              const Eigen::VectorXd& weights, bool with_scale) {
  const Eigen::RowVector3d c = (weights.transpose() * moved) / weights.sum();
  const int unknowns = with_scale ? 7 : 6;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(unknowns, unknowns);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(unknowns);
  for (Eigen::Index i = 0; i < moved.rows(); ++i) {
    if (weights[i] <= 0) continue;
    const Eigen::Vector3d x = (moved.row(i) - c).transpose(), n = target_normals.row(i).transpose();
    Eigen::VectorXd a(unknowns);
    a.head<3>() = x.cross(n);
    a.segment<3>(3) = n;
    if (with_scale) a[6] = x.dot(n);
    const double r = (moved.row(i) - targets.row(i)).dot(target_normals.row(i));
    H += weights[i] * a * a.transpose();
    g += weights[i] * r * a;
  }
  H.diagonal().array() += 1e-9 * H.trace() / unknowns;
  const Eigen::VectorXd d = -H.ldlt().solve(g);
  const Eigen::Vector3d omega = d.head<3>();
  Alignment step;
  if (omega.norm() > 0) step.rotation = Eigen::AngleAxisd(omega.norm(), omega / omega.norm()).toRotationMatrix();
  step.scale = with_scale ? 1.0 + d[6] : 1.0;
  step.translation = c - step.scale * c * step.rotation.transpose() + d.segment<3>(3).transpose();
  return step;
}

}  // namespace

IcpResult icp(const Vertices& points, const Vertices& normals, const SurfaceIndex& surface, const Alignment& start,
              const IcpOptions& o) {
  if (points.rows() < 7) throw InputError("ICP needs at least 7 points, got " + std::to_string(points.rows()));
  const double cos_limit = std::cos(o.max_normal_angle_degrees * M_PI / 180.0);
  IcpResult r;
  r.transform = start;
  for (r.iterations = 0; r.iterations < o.iterations; ++r.iterations) {
    const Vertices moved = apply_alignment(r.transform, points);
    const std::vector<SurfacePoint> hits = surface.closest_all(moved, o.threads);
    const double cutoff = std::max(o.reject_factor * median_distance(hits), o.min_cutoff);
    Eigen::VectorXd weights = Eigen::VectorXd::Zero(points.rows());
    Vertices targets(points.rows(), 3), target_normals(points.rows(), 3);
    double sum2 = 0;
    for (Eigen::Index i = 0; i < points.rows(); ++i) {
      const SurfacePoint& h = hits[static_cast<size_t>(i)];
      targets.row(i) = h.point;
      target_normals.row(i) = h.normal;
      if (h.on_boundary || h.distance > cutoff || h.normal.squaredNorm() == 0) continue;
      if (!o.used_faces.empty() && !o.used_faces[static_cast<size_t>(h.face)]) continue;
      // A raw scan's winding is unknown, so a normal and its opposite agree.
      if (normals.rows() > 0 && std::abs((normals.row(i) * r.transform.rotation.transpose()).dot(h.normal)) < cos_limit) continue;
      weights[i] = 1;
      sum2 += h.distance * h.distance;
    }
    r.inlier_share = weights.sum() / static_cast<double>(points.rows());
    if (weights.sum() < 7) break;
    r.inlier_rms = std::sqrt(sum2 / weights.sum());
    const Alignment step = point_to_plane_step(moved, targets, target_normals, weights, o.with_scale);
    r.transform = compose(step, r.transform);
    const double moved_by = (apply_alignment(step, moved) - moved).rowwise().norm().mean();
    if (moved_by <= o.tolerance * std::max(r.inlier_rms, 1e-300)) break;
  }
  const std::vector<SurfacePoint> hits = surface.closest_all(apply_alignment(r.transform, points), o.threads);
  r.median_distance = median_distance(hits);
  return r;
}

IcpResult search_pose(const Vertices& points, const Vertices& normals, const SurfaceIndex& surface,
                      const PoseSearchOptions& o) {
  const Eigen::VectorXi subset = even_subsample(points.rows(), o.coarse_points);
  const Vertices coarse_points = select_rows(points, subset), coarse_normals = select_rows(normals, subset);
  const Eigen::RowVector3d point_centre = points.colwise().mean(), surface_centre = surface.vertices().colwise().mean();
  std::vector<Eigen::Matrix3d> rotations;
  const Eigen::Matrix3d axes_points = principal_axes(points), axes_surface = principal_axes(surface.vertices());
  for (const Eigen::Vector3d& signs : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, -1, -1), Eigen::Vector3d(-1, 1, -1),
                                      Eigen::Vector3d(-1, -1, 1)})
    rotations.push_back(axes_surface * signs.asDiagonal() * axes_points.transpose());
  rotations.push_back(Eigen::Matrix3d::Identity());
  for (int axis = 0; axis < 3; ++axis)
    for (const double degrees : {45.0, -45.0})
      rotations.push_back(Eigen::AngleAxisd(degrees * M_PI / 180.0, Eigen::Vector3d::Unit(axis)).toRotationMatrix());

  IcpOptions coarse = o.icp;
  coarse.iterations = o.coarse_iterations;
  IcpResult best;
  double best_score = std::numeric_limits<double>::infinity();
  for (const Eigen::Matrix3d& rotation : rotations) {
    Alignment start;
    start.rotation = rotation;
    start.translation = surface_centre - point_centre * rotation.transpose();
    const IcpResult trial = icp(coarse_points, coarse_normals, surface, start, coarse);
    if (trial.transform.scale < 0.5 || trial.transform.scale > 2.0) continue;  // collapsed onto a part
    // In the points' own units, so that shrinking them onto the surface does not look like a better fit.
    const double score = trial.median_distance / trial.transform.scale / std::max(trial.inlier_share, 0.05);
    if (score < best_score) {
      best_score = score;
      best = trial;
    }
  }
  if (!std::isfinite(best_score)) throw InputError("no starting pose brought the scan onto the model's mean shape");
  return icp(points, normals, surface, best.transform, o.icp);
}

}  // namespace ledvae
