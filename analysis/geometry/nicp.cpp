#include "analysis/geometry/nicp.h"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <set>

#include "analysis/core/errors.h"
#include "analysis/geometry/normals.h"

namespace ledvae {

namespace {

std::vector<std::pair<int, int>> unique_edges(const Faces& F) {
  std::set<std::pair<int, int>> edges;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  return {edges.begin(), edges.end()};
}

}  // namespace

bool match_is_trusted(const SurfacePoint& hit, const Eigen::RowVector3d& vertex_normal, double cutoff, double cos_limit,
                      bool oriented) {
  if (hit.on_boundary || hit.distance > cutoff) return false;
  const double agreement = vertex_normal.dot(hit.normal);
  return vertex_normal.squaredNorm() == 0 || (oriented ? agreement : std::abs(agreement)) >= cos_limit;
}

NicpResult nicp(const Mesh& start, const SurfaceIndex& scan, const NicpOptions& o) {
  const Eigen::Index n = start.V.rows();
  if (n == 0 || start.F.rows() == 0) throw InputError("non-rigid ICP needs a template with vertices and faces");
  const Eigen::RowVector3d centre = start.V.colwise().mean();
  const double spread = std::sqrt((start.V.rowwise() - centre).rowwise().squaredNorm().mean());
  const double unit = spread > 0 ? spread : 1.0;
  const Vertices v = (start.V.rowwise() - centre) / unit;  // D's positions, normalised

  // alpha^2 (M^T M (x) G^2) has the pattern of the graph Laplacian per coordinate; the data term adds a
  // dense 4 x 4 block per vertex. The pattern is fixed, so it is analysed once.
  const std::vector<std::pair<int, int>> edges = unique_edges(start.F);
  const Eigen::Vector4d g2(1, 1, 1, o.gamma * o.gamma);
  auto system = [&](double alpha, const Eigen::VectorXd& weight2) {
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(static_cast<size_t>(edges.size() * 16 + static_cast<size_t>(n) * 16));
    Eigen::VectorXd degree = Eigen::VectorXd::Zero(n);
    for (const auto& [a, b] : edges) {
      degree[a] += 1;
      degree[b] += 1;
      for (int k = 0; k < 4; ++k) {
        t.emplace_back(4 * a + k, 4 * b + k, -alpha * alpha * g2[k]);
        t.emplace_back(4 * b + k, 4 * a + k, -alpha * alpha * g2[k]);
      }
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector4d h(v(i, 0), v(i, 1), v(i, 2), 1.0);
      const Eigen::Matrix4d block = weight2[i] * h * h.transpose() + alpha * alpha * degree[i] * Eigen::Matrix4d(g2.asDiagonal());
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) t.emplace_back(static_cast<int>(4 * i + a), static_cast<int>(4 * i + b), block(a, b));
    }
    Eigen::SparseMatrix<double> N(4 * n, 4 * n);
    N.setFromTriplets(t.begin(), t.end());
    return N;
  };

  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(4 * n, 3);
  for (Eigen::Index i = 0; i < n; ++i) X.block<3, 3>(4 * i, 0).setIdentity();
  auto positions = [&](const Eigen::MatrixXd& x) {
    Vertices out(n, 3);
    for (Eigen::Index i = 0; i < n; ++i)
      out.row(i) = v.row(i) * x.block<3, 3>(4 * i, 0) + x.row(4 * i + 3);
    return out;
  };
  const double cos_limit = std::cos(o.max_normal_angle_degrees * M_PI / 180.0);
  if (o.landmark_targets.rows() != static_cast<Eigen::Index>(o.landmark_vertices.size()) ||
      (o.landmark_targets.rows() > 0 && o.landmark_targets.cols() != 3))
    throw UsageError("non-rigid ICP: one 3D target per landmark vertex is needed");
  for (const int vertex : o.landmark_vertices)
    if (vertex < 0 || vertex >= n) throw UsageError("non-rigid ICP: a landmark vertex is not a vertex of the template");
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
  bool analysed = false;
  NicpResult r;
  r.supported.assign(static_cast<size_t>(n), false);
  for (const double alpha : o.stiffness) {
    for (int step = 0; step < o.iterations_per_stiffness; ++step, ++r.iterations) {
      const Vertices current = (positions(X) * unit).rowwise() + centre;
      const Vertices normals = vertex_normals(current, start.F);
      const std::vector<SurfacePoint> hits = scan.closest_all(current, o.threads);
      const double cutoff = std::max(o.reject_factor * median_distance(hits), o.min_cutoff);
      Eigen::VectorXd weight2(n);
      Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(4 * n, 3);
      for (Eigen::Index i = 0; i < n; ++i) {
        const SurfacePoint& h = hits[static_cast<size_t>(i)];
        const bool trusted = match_is_trusted(h, normals.row(i), cutoff, cos_limit);
        r.supported[static_cast<size_t>(i)] = trusted;
        const Eigen::RowVector3d target = trusted ? Eigen::RowVector3d((h.point - centre) / unit) : Eigen::RowVector3d(v.row(i));
        weight2[i] = trusted ? 1.0 : o.unsupported_weight * o.unsupported_weight;
        const Eigen::Vector4d hv(v(i, 0), v(i, 1), v(i, 2), 1.0);
        rhs.block<4, 3>(4 * i, 0) = weight2[i] * hv * target;
      }
      const double beta2 = o.landmark_weight * o.landmark_weight;
      for (size_t k = 0; k < o.landmark_vertices.size(); ++k) {
        const int i = o.landmark_vertices[k];
        const Eigen::Vector4d hv(v(i, 0), v(i, 1), v(i, 2), 1.0);
        weight2[i] += beta2;  // the block of vertex i is weight2 [v_i 1]^T [v_i 1]: both terms share it
        rhs.block<4, 3>(4 * i, 0) += beta2 * hv * ((o.landmark_targets.row(static_cast<Eigen::Index>(k)) - centre) / unit);
      }
      const Eigen::SparseMatrix<double> N = system(alpha, weight2);
      if (!analysed) {
        solver.analyzePattern(N);
        analysed = true;
      }
      solver.factorize(N);
      if (solver.info() != Eigen::Success) throw InputError("non-rigid ICP: the stiffness system could not be factorised");
      const Eigen::MatrixXd next = solver.solve(rhs);
      const double change = (next - X).rowwise().norm().mean();
      X = next;
      if (change < o.convergence) break;
    }
  }
  r.V = (positions(X) * unit).rowwise() + centre;
  const std::vector<SurfacePoint> hits = scan.closest_all(r.V, o.threads);
  r.distance.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) r.distance[i] = hits[static_cast<size_t>(i)].distance;
  return r;
}

}  // namespace ledvae
