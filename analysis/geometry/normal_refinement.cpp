#include "analysis/geometry/normal_refinement.h"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/geometry/normals.h"
#include "analysis/geometry/smooth_field.h"

namespace ledvae {

NicpResult refine_along_normals(const Mesh& start, const SurfaceIndex& scan, const NormalRefinementOptions& o) {
  const Eigen::Index n = start.V.rows();
  if (n == 0 || start.F.rows() == 0) throw InputError("a normal refinement needs a mesh with vertices and faces");
  const Vertices normals = vertex_normals(start.V, start.F);
  std::vector<std::pair<int, int>> edges;
  for (Eigen::Index f = 0; f < start.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = start.F(f, k), b = start.F(f, (k + 1) % 3);
      edges.emplace_back(std::min(a, b), std::max(a, b));  // once per face beside it
    }
  const double cos_limit = std::cos(o.max_normal_angle_degrees * M_PI / 180.0);
  Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
  NicpResult r;
  r.supported.assign(static_cast<size_t>(n), false);
  SmoothFieldSolver field(n, edges, "normal refinement");
  auto current = [&] { return Vertices(start.V + normals.cwiseProduct(d.replicate(1, 3))); };
  for (const double alpha : o.smoothness) {
    for (int pass = 0; pass < o.iterations_per_stage; ++pass, ++r.iterations) {
      const Vertices x = current();
      const std::vector<SurfacePoint> hits = scan.closest_all(x, o.threads);
      const double cutoff = std::max(o.reject_factor * median_distance(hits), o.min_cutoff);
      const Vertices moved_normals = vertex_normals(x, start.F);
      Eigen::VectorXd weight(n), target(n);
      for (Eigen::Index i = 0; i < n; ++i) {
        const SurfacePoint& h = hits[static_cast<size_t>(i)];
        const bool trusted = match_is_trusted(h, moved_normals.row(i), cutoff, cos_limit);
        r.supported[static_cast<size_t>(i)] = trusted;
        // Point-to-plane along n_i: the step t with h.normal . (x_i + t n_i - h.point) = 0.
        const double along = h.normal.dot(normals.row(i));
        weight[i] = trusted ? 1.0 : o.unsupported_weight * o.unsupported_weight;
        target[i] = trusted && std::abs(along) > 0.2 ? d[i] + h.normal.dot(h.point - x.row(i)) / along : (trusted ? d[i] : 0.0);
      }
      d = field.solve(weight, alpha, target);
    }
  }
  r.V = current();
  const std::vector<SurfacePoint> hits = scan.closest_all(r.V, o.threads);
  r.distance.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) r.distance[i] = hits[static_cast<size_t>(i)].distance;
  return r;
}

}  // namespace ledvae
