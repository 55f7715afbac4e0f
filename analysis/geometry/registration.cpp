#include "analysis/geometry/registration.h"
#include "analysis/core/interruption.h"

#include <Eigen/Geometry>
#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <algorithm>
#include <memory>
#include <cmath>

#include "analysis/core/enum_names.h"
#include "analysis/core/errors.h"
#include "analysis/geometry/normals.h"
#include "analysis/geometry/rigid_registration.h"

namespace ledvae {

constexpr EnumName<FitStages> kFitStagesNames[] = {
    {FitStages::PriorThenNicp, "prior+nicp"}, {FitStages::PriorThenNormal, "prior+normal"}, {FitStages::PriorOnly, "prior"}, {FitStages::NicpOnly, "nicp"}};

FitStages parse_fit_stages(const std::string& text) { return parse_enum(kFitStagesNames, text, "--fit"); }
const char* fit_stages_name(FitStages stages) { return enum_name(kFitStagesNames, stages); }

double masked_quantile(const Eigen::VectorXd& values, const std::vector<bool>& mask, double q) {
  std::vector<double> kept;
  for (Eigen::Index i = 0; i < values.size(); ++i)
    if (mask.empty() || mask[static_cast<size_t>(i)]) kept.push_back(values[i]);
  if (kept.empty()) return 0;
  const auto k = static_cast<size_t>(std::min<double>(static_cast<double>(kept.size() - 1), std::floor(q * static_cast<double>(kept.size()))));
  std::nth_element(kept.begin(), kept.begin() + static_cast<std::ptrdiff_t>(k), kept.end());
  return kept[k];
}

double masked_mean(const Eigen::VectorXd& values, const std::vector<bool>& mask) {
  double sum = 0;
  long count = 0;
  for (Eigen::Index i = 0; i < values.size(); ++i)
    if (mask.empty() || mask[static_cast<size_t>(i)]) sum += values[i], ++count;
  return count ? sum / static_cast<double>(count) : 0.0;
}

namespace {

// The scan (its vertices subsampled, with normals) and its surface, moved into the model's frame.
struct PosedScan {
  Vertices points, normals;
  std::unique_ptr<SurfaceIndex> surface;
};

PosedScan pose_scan(const Mesh& scan, const Vertices& points, const Vertices& normals, const Alignment& pose) {
  PosedScan p;
  p.points = apply_alignment(pose, points);
  p.normals = normals * pose.rotation.transpose();
  p.surface = std::make_unique<SurfaceIndex>(apply_alignment(pose, scan.V), scan.F);
  return p;
}

// Rows 3i..3i+2 of the generator's Jacobian (3N x L) belong to vertex i.
Eigen::MatrixXd generator_jacobian(const Generator& g, const Eigen::RowVectorXd& z, double h) {
  const Eigen::Index L = z.size();
  Eigen::MatrixXd codes(2 * L, L);
  for (Eigen::Index l = 0; l < L; ++l) {
    codes.row(2 * l) = z;
    codes.row(2 * l + 1) = z;
    codes(2 * l, l) += h;
    codes(2 * l + 1, l) -= h;
  }
  const std::vector<Vertices> meshes = g(codes);
  const Eigen::Index n = meshes.front().rows();
  Eigen::MatrixXd J(3 * n, L);
  for (Eigen::Index l = 0; l < L; ++l) {
    const Vertices d = (meshes[static_cast<size_t>(2 * l)] - meshes[static_cast<size_t>(2 * l + 1)]) / (2 * h);
    J.col(l) = Eigen::Map<const Eigen::VectorXd>(d.data(), 3 * n);  // row-major: x0 y0 z0 x1 ...
  }
  return J;
}

struct FitState {
  Eigen::RowVectorXd z;
  Alignment pose;
};

// Gauss-Newton on  (mean r_t^2 + mean r_s^2) / (2 noise^2) + lambda ||z||^2  with point-to-plane
// residuals both ways (template vertex -> scan surface, scan point -> template surface), each match
// trusted only off the other surface's boundary, within a robust cut-off and with agreeing normals.
// The pose is a variable of the same step (a small rotation and translation of the scan about its
// centroid, and a scale with fit_scale), not refitted between steps: a shape space learned from meshes
// in their own frame holds near-rigid modes, and a pose refitted alone trades them for a rigid motion,
// which slides the vertices along the surface (measured on a real face model's population).
FitState fit_prior(const Mesh& scan, const Vertices& points, const Vertices& normals, const RegistrationModel& model,
                   FitState state, const RegistrationOptions& o, const std::vector<bool>& used_faces) {
  const std::vector<bool>& trusted = o.trusted_vertices;
  const Faces& F = model.template_mesh.F;
  const double cos_limit = std::cos(o.nicp.max_normal_angle_degrees * M_PI / 180.0);
  const double scale2 = 1.0 / (2.0 * o.noise * o.noise);
  const bool with_scale = o.fit_scale && used_faces.empty();  // on part of the template the size is the search's (above)
  const Eigen::Index L = state.z.size(), P = with_scale ? 7 : 6, n_params = L + P;
  Eigen::MatrixXd J;
  for (int iteration = 0; iteration < o.prior_iterations; ++iteration) {
    throw_if_interrupted("while fitting the prior to a scan");
    const Vertices Y = model.generator(state.z).front();
    // The generator is close to linear in z (its linear read-out path dominates), so its Jacobian
    // changes slowly; recomputing it costs 2L decodes.
    if (iteration % std::max(1, o.jacobian_every) == 0) J = generator_jacobian(model.generator, state.z, o.jacobian_step);
    const PosedScan posed = pose_scan(scan, points, normals, state.pose);
    const Eigen::RowVector3d centre = posed.points.colwise().mean();
    const double spread = std::max(vertex_spread(posed.points), 1e-12);
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n_params, n_params);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(n_params);
    auto add_term = [&](const Eigen::MatrixXd& A, const Eigen::VectorXd& r) {
      if (r.size() == 0) return;
      const double w = scale2 / static_cast<double>(r.size());
      H += w * A.transpose() * A;
      g += w * A.transpose() * r;
    };
    // The pose columns of a residual n . (template side - scan side) at scan point p: the scan moves by
    // omega x q + t (+ sigma q), q = (p - centre) / spread, so the residual changes by -n . that.
    auto pose_columns = [&](const Eigen::RowVector3d& n, const Eigen::RowVector3d& p, auto&& a) {
      const Eigen::RowVector3d q = (p - centre) / spread;
      a.segment(L, 3) = -q.cross(n);
      a.segment(L + 3, 3) = -n;
      if (with_scale) a(L + 6) = -n.dot(q);
    };
    // One direction's point-to-plane term: per used match (a vertex or a scan point) its residual and
    // its row of the Jacobian, filled by `match`.
    auto add_matches = [&](const std::vector<Eigen::Index>& used, const auto& match) {
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(used.size()), n_params);
      Eigen::VectorXd r(A.rows());
      for (Eigen::Index k = 0; k < A.rows(); ++k) match(used[static_cast<size_t>(k)], r[k], A.row(k));
      if (o.robust_prior_fit && r.size() > 0) {
        // Cauchy weights (iteratively reweighted least squares) on a scale of 1.5 times the median |r|
        // (at least 3 noise levels): hair, a collar or anatomy the template lacks pull as little as noise.
        std::vector<double> magnitudes(static_cast<size_t>(r.size()));
        for (Eigen::Index k = 0; k < r.size(); ++k) magnitudes[static_cast<size_t>(k)] = std::abs(r[k]);
        std::nth_element(magnitudes.begin(), magnitudes.begin() + static_cast<std::ptrdiff_t>(magnitudes.size() / 2), magnitudes.end());
        const double c = std::max(3 * o.noise, 1.5 * magnitudes[magnitudes.size() / 2]);
        for (Eigen::Index k = 0; k < r.size(); ++k) {
          const double w = 1.0 / std::sqrt(1.0 + (r[k] / c) * (r[k] / c));
          r[k] *= w;
          A.row(k) *= w;
        }
      }
      add_term(A, r);
    };
    {  // template vertex -> scan surface
      const std::vector<SurfacePoint> hits = posed.surface->closest_all(Y, o.threads);
      const double cutoff = std::max(3 * median_distance(hits), o.max_distance);
      const Vertices template_normals = vertex_normals(Y, F);
      std::vector<Eigen::Index> used;
      for (Eigen::Index i = 0; i < Y.rows(); ++i)
        if ((trusted.empty() || trusted[static_cast<size_t>(i)]) &&
            match_is_trusted(hits[static_cast<size_t>(i)], template_normals.row(i), cutoff, cos_limit))
          used.push_back(i);
      add_matches(used, [&](Eigen::Index i, double& r, auto&& a) {
        const SurfacePoint& h = hits[static_cast<size_t>(i)];
        r = h.normal.dot(Y.row(i) - h.point);
        a.head(L) = h.normal * J.middleRows(3 * i, 3);
        pose_columns(h.normal, h.point, a);
      });
    }
    {  // scan point -> template surface
      const SurfaceIndex surface(Y, F);
      const std::vector<SurfacePoint> hits = surface.closest_all(posed.points, o.threads);
      const double cutoff = std::max(3 * median_distance(hits), o.max_distance);
      std::vector<Eigen::Index> used;
      for (Eigen::Index p = 0; p < posed.points.rows(); ++p)
        if ((used_faces.empty() || used_faces[static_cast<size_t>(hits[static_cast<size_t>(p)].face)]) &&
            match_is_trusted(hits[static_cast<size_t>(p)], posed.normals.row(p), cutoff, cos_limit))
          used.push_back(p);
      add_matches(used, [&](Eigen::Index p, double& r, auto&& a) {
        const SurfacePoint& h = hits[static_cast<size_t>(p)];
        r = h.normal.dot(h.point - posed.points.row(p));
        Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(3, L);
        for (int c = 0; c < 3; ++c) rows += h.barycentric[c] * J.middleRows(3 * F(h.face, c), 3);
        a.head(L) = h.normal * rows;
        pose_columns(h.normal, posed.points.row(p), a);
      });
    }
    H.diagonal().head(L).array() += o.prior_weight;
    g.head(L) += o.prior_weight * state.z.transpose();
    // A trace of damping keeps the pose block solvable when the scan cannot fix a direction (a sphere).
    H.diagonal().tail(P).array() += 1e-9 * std::max(1.0, H.diagonal().tail(P).maxCoeff());
    const Eigen::VectorXd step = -H.ldlt().solve(g);
    state.z += step.head(L).transpose();
    Alignment move;
    const Eigen::Vector3d omega = step.segment(L, 3) / spread;
    if (omega.norm() > 0) move.rotation = Eigen::AngleAxisd(omega.norm(), omega.normalized()).toRotationMatrix();
    move.scale = with_scale ? 1 + step(L + 6) / spread : 1.0;
    move.translation = centre - move.scale * centre * move.rotation.transpose() + step.segment(L + 3, 3).transpose();
    state.pose = compose(move, state.pose);
    const bool pose_settled = omega.norm() < 1e-5 && step.segment(L + 3, 3).norm() < 1e-5 * spread;
    if (step.head(L).norm() < 1e-2 && pose_settled) break;
  }
  return state;
}

// Distances of the template vertices to the posed scan and whether each match is trusted.
void measure_fit(const Mesh& fitted, const SurfaceIndex& scan, const RegistrationOptions& o, Registration& r) {
  const std::vector<SurfacePoint> hits = scan.closest_all(fitted.V, o.threads);
  const double cutoff = std::max(3 * median_distance(hits), o.max_distance);
  const double cos_limit = std::cos(o.nicp.max_normal_angle_degrees * M_PI / 180.0);
  const Vertices normals = vertex_normals(fitted.V, fitted.F);
  r.distance.resize(fitted.V.rows());
  r.supported.assign(static_cast<size_t>(fitted.V.rows()), false);
  for (Eigen::Index i = 0; i < fitted.V.rows(); ++i) {
    r.distance[i] = hits[static_cast<size_t>(i)].distance;
    r.supported[static_cast<size_t>(i)] = match_is_trusted(hits[static_cast<size_t>(i)], normals.row(i), cutoff, cos_limit);
  }
}

}  // namespace

// The scan with its faces wound like the template's: after the pose, most trusted matches of its
// points on the mean shape must face the same way (a camera's winding is its own).
Mesh oriented_like_template(const Mesh& scan, const Vertices& points, const Vertices& normals, const SurfaceIndex& mean_surface,
                            const Alignment& pose, const RegistrationOptions& o) {
  const Vertices moved = apply_alignment(pose, points), turned = normals * pose.rotation.transpose();
  const std::vector<SurfacePoint> hits = mean_surface.closest_all(moved, o.threads);
  const double cutoff = std::max(3 * median_distance(hits), o.max_distance);
  double agreement = 0;
  for (Eigen::Index p = 0; p < moved.rows(); ++p)
    if (!hits[static_cast<size_t>(p)].on_boundary && hits[static_cast<size_t>(p)].distance <= cutoff)
      agreement += turned.row(p).dot(hits[static_cast<size_t>(p)].normal);
  if (agreement >= 0) return scan;
  Mesh flipped = scan;
  flipped.F.col(1).swap(flipped.F.col(2));
  return flipped;
}

std::vector<bool> faces_within(const Faces& F, const std::vector<bool>& vertices) {
  if (vertices.empty()) return {};
  if (vertices.size() < static_cast<size_t>(F.maxCoeff() + 1))
    throw UsageError("the trusted vertices do not cover the template");
  std::vector<bool> inside(static_cast<size_t>(F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    inside[static_cast<size_t>(f)] = vertices[static_cast<size_t>(F(f, 0))] && vertices[static_cast<size_t>(F(f, 1))] && vertices[static_cast<size_t>(F(f, 2))];
  return inside;
}

void check_landmark_pairs(const LandmarkPairs& pairs) {
  const Eigen::Index n = pairs.scan_points.rows();
  if (n < 3)
    throw InputError("only " + std::to_string(n) + " of the scan's landmarks are named among the template's; a pose needs 3");
  const Vertices centred = pairs.scan_points.rowwise() - pairs.scan_points.colwise().mean();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred);
  if (!(svd.singularValues()[1] > 1e-6 * svd.singularValues()[0]))
    throw InputError("the scan's landmarks lie on one line; they cannot fix a rotation");
}

namespace {
// The pose from landmarks: their Procrustes fit onto the mean shape's landmark vertices, refined by ICP.
IcpResult landmark_pose(const Vertices& points, const Vertices& normals, const SurfaceIndex& mean_surface, const LandmarkPairs& pairs,
                        const IcpOptions& icp_options) {
  check_landmark_pairs(pairs);
  Vertices targets(pairs.scan_points.rows(), 3);
  for (Eigen::Index k = 0; k < targets.rows(); ++k) targets.row(k) = mean_surface.vertices().row(pairs.template_vertices[static_cast<size_t>(k)]);
  const Alignment start = procrustes(pairs.scan_points, targets, icp_options.with_scale);
  return icp(points, normals, mean_surface, start, icp_options);
}
}  // namespace

Registration register_scan(const Mesh& raw_scan, const RegistrationModel& model, const RegistrationOptions& o,
                           const LandmarkPairs* landmarks) {
  const bool prior = o.stages != FitStages::NicpOnly;
  if (prior && !model.generator) throw UsageError("--fit " + std::string(fit_stages_name(o.stages)) + " needs a trained model (its generator is the prior); use --fit nicp");
  const Eigen::VectorXi subset = even_subsample(raw_scan.V.rows(), o.scan_points);
  const Vertices points = select_rows(raw_scan.V, subset), raw_normals = select_rows(vertex_normals(raw_scan.V, raw_scan.F), subset);

  Registration r;
  const SurfaceIndex mean_surface(model.template_mesh.V, model.template_mesh.F);
  const std::vector<bool> used_faces = faces_within(model.template_mesh.F, o.trusted_vertices);
  PoseSearchOptions search;
  search.icp.min_cutoff = o.max_distance;
  search.icp.threads = o.threads;
  IcpResult pose;
  if (landmarks) {
    IcpOptions options = search.icp;
    options.with_scale = o.fit_scale;
    pose = landmark_pose(points, raw_normals, mean_surface, *landmarks, options);
  } else {
    pose = search_pose(points, raw_normals, mean_surface, search);
  }
  if (!o.fit_scale && !landmarks) {
    // Keep the scan's size: a rigid fit from the similarity's rotation, centroids kept together.
    Alignment start = pose.transform;
    const Eigen::RowVector3d centre = points.colwise().mean();
    start.translation = apply_alignment(pose.transform, centre) - centre * start.rotation.transpose();
    start.scale = 1;
    IcpOptions rigid = search.icp;
    rigid.with_scale = false;
    pose = icp(points, raw_normals, mean_surface, start, rigid);
  }
  // The search matched the whole mean shape (from afar, the hair and the shoulders help to find the head);
  // the pose is then refined on the trusted regions alone, which the hair and the collar do not pull.
  const double inlier_share = pose.inlier_share;
  if (!used_faces.empty()) {
    // Matched onto part of the mean shape only, a similarity can shrink the scan into it (measured: one ICT
    // face of six went to a third of its size). A size that moves by more than 20 % from the whole-head
    // search's (hair makes a head look up to about 15 % larger) is not taken: the refinement is then rigid.
    IcpOptions trusted = search.icp;
    trusted.with_scale = o.fit_scale;
    trusted.used_faces = used_faces;
    IcpResult refined = icp(points, raw_normals, mean_surface, pose.transform, trusted);
    if (o.fit_scale && std::abs(std::log(refined.transform.scale / pose.transform.scale)) > std::log(1.2)) {
      trusted.with_scale = false;
      refined = icp(points, raw_normals, mean_surface, pose.transform, trusted);
    }
    pose = refined;
  }
  const Mesh scan = oriented_like_template(raw_scan, points, raw_normals, mean_surface, pose.transform, o);
  const Vertices normals = select_rows(vertex_normals(scan.V, scan.F), subset);
  r.pose = pose.transform;
  r.rigid_residual = pose.median_distance;
  r.inlier_share = inlier_share;

  FitState state{Eigen::RowVectorXd::Zero(model.latent_size), r.pose};
  Mesh fitted{model.template_mesh.V, model.template_mesh.F, {}};
  if (prior) {
    state = fit_prior(scan, points, normals, model, state, o, used_faces);
    r.code = state.z;
    r.pose = state.pose;
    fitted.V = model.generator(state.z).front();
  }
  const Mesh posed_scan_mesh{apply_alignment(r.pose, scan.V), scan.F, {}};
  const SurfaceIndex posed_scan(posed_scan_mesh.V, posed_scan_mesh.F);
  if (o.features) {
    if (o.feature.radii.empty() || o.feature.search_radii.empty())
      throw UsageError("the feature refinement needs its descriptor and search radii (model units)");
    FeatureRefinementOptions feature = o.feature;
    feature.min_cutoff = std::max(feature.min_cutoff, 4 * o.noise);
    feature.threads = o.threads;
    fitted.V = refine_by_features(fitted, posed_scan_mesh, posed_scan, feature).V;
  }
  if (o.stages == FitStages::PriorThenNicp || o.stages == FitStages::NicpOnly) {
    NicpOptions nicp = o.nicp;
    nicp.min_cutoff = std::max(nicp.min_cutoff, o.max_distance);
    nicp.threads = o.threads;
    if (landmarks && o.nicp_follows_landmarks) {
      nicp.landmark_vertices = landmarks->template_vertices;
      nicp.landmark_targets = apply_alignment(r.pose, landmarks->scan_points);
    }
    fitted.V = ledvae::nicp(fitted, posed_scan, nicp).V;
  } else if (o.stages == FitStages::PriorThenNormal) {
    NormalRefinementOptions normal = o.normal;
    // After the prior fit the scan is within a few noise levels of the surface; a match farther than
    // that is another part of the scan (measured: with --max-distance-mm as the floor, as NICP has it,
    // the refinement moved vertices onto wrong surfaces and undid the prior's correspondence).
    normal.min_cutoff = std::max(normal.min_cutoff, 4 * o.noise);
    normal.threads = o.threads;
    fitted.V = refine_along_normals(fitted, posed_scan, normal).V;
  }
  measure_fit(fitted, posed_scan, o, r);
  r.registered = std::move(fitted);
  r.support_share = static_cast<double>(std::count(r.supported.begin(), r.supported.end(), true)) /
                    static_cast<double>(std::max<size_t>(1, r.supported.size()));
  r.distance_median = masked_quantile(r.distance, r.supported, 0.5);
  r.distance_p95 = masked_quantile(r.distance, r.supported, 0.95);
  r.distance_mean = masked_mean(r.distance, r.supported);
  if (landmarks) {
    const Vertices posed = apply_alignment(r.pose, landmarks->scan_points);
    double total = 0;
    for (Eigen::Index k = 0; k < posed.rows(); ++k)
      total += (r.registered.V.row(landmarks->template_vertices[static_cast<size_t>(k)]) - posed.row(k)).norm();
    r.landmark_distance = total / static_cast<double>(posed.rows());
  }
  return r;
}

}  // namespace ledvae
