#include "analysis/geometry/feature_refinement.h"

#include <Eigen/Geometry>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include "analysis/core/errors.h"
#include "analysis/geometry/graph.h"
#include "analysis/core/parallel.h"
#include "analysis/geometry/normals.h"
#include "analysis/geometry/smooth_field.h"

namespace ledvae {

namespace {

// Points hashed into cubes of one size; the points within r of a query, r at most the cube size.
class RadiusGrid {
 public:
  RadiusGrid(const Vertices& points, double cell) : points_(points), cell_(cell > 0 ? cell : 1.0) {
    for (Eigen::Index i = 0; i < points.rows(); ++i) buckets_[key(cube(points.row(i)))].push_back(static_cast<int>(i));
  }
  // Indices in ascending order within each cube, cubes in a fixed order: the result does not depend on timing.
  void within(const Eigen::RowVector3d& q, double r, std::vector<int>& out) const {
    out.clear();
    const std::array<long long, 3> c = cube(q);
    const double r2 = r * r;
    for (long long dx = -1; dx <= 1; ++dx)
      for (long long dy = -1; dy <= 1; ++dy)
        for (long long dz = -1; dz <= 1; ++dz) {
          const auto it = buckets_.find(key({c[0] + dx, c[1] + dy, c[2] + dz}));
          if (it == buckets_.end()) continue;
          for (const int j : it->second)
            if ((points_.row(j) - q).squaredNorm() <= r2) out.push_back(j);
        }
  }

 private:
  std::array<long long, 3> cube(const Eigen::RowVector3d& p) const {
    return {static_cast<long long>(std::floor(p[0] / cell_)), static_cast<long long>(std::floor(p[1] / cell_)),
            static_cast<long long>(std::floor(p[2] / cell_))};
  }
  static long long key(const std::array<long long, 3>& c) {
    return ((c[0] & 0x1FFFFF) << 42) | ((c[1] & 0x1FFFFF) << 21) | (c[2] & 0x1FFFFF);
  }
  const Vertices& points_;
  double cell_;
  std::unordered_map<long long, std::vector<int>> buckets_;
};

Eigen::VectorXd vertex_areas(const Mesh& mesh) {
  Eigen::VectorXd area = Eigen::VectorXd::Zero(mesh.V.rows());
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::RowVector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
    const double third = (b - a).cross(c - a).norm() / 6.0;
    for (int k = 0; k < 3; ++k) area[mesh.F(f, k)] += third;
  }
  return area;
}

double robust_spread(Eigen::VectorXd values) {
  if (values.size() == 0) return 1;
  std::vector<double> v(values.data(), values.data() + values.size());
  auto median = [](std::vector<double>& x) {
    std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(x.size() / 2), x.end());
    return x[x.size() / 2];
  };
  const double m = median(v);
  for (double& x : v) x = std::abs(x - m);
  const double mad = 1.4826 * median(v);
  return mad > 1e-12 ? mad : 1.0;
}

}  // namespace

Eigen::MatrixXd shape_descriptors(const Mesh& mesh, const std::vector<double>& radii, int threads) {
  if (mesh.V.rows() == 0 || mesh.F.rows() == 0) throw InputError("shape descriptors need a mesh with vertices and faces");
  if (radii.empty()) throw InputError("shape descriptors need at least one radius");
  const double largest = *std::max_element(radii.begin(), radii.end());
  if (!(radii.front() > 0)) throw InputError("shape descriptor radii must be positive");
  const Vertices normals = vertex_normals(mesh.V, mesh.F);
  const Eigen::VectorXd area = vertex_areas(mesh);
  const RadiusGrid grid(mesh.V, largest);
  const int K = static_cast<int>(radii.size());
  Eigen::MatrixXd h(mesh.V.rows(), K);
  parallel_for(mesh.V.rows(), threads, [&](long long i) {
    std::vector<int> near;
    const Eigen::RowVector3d p = mesh.V.row(i);
    grid.within(p, largest, near);
    std::vector<Eigen::RowVector3d> sum(static_cast<size_t>(K), Eigen::RowVector3d::Zero());
    std::vector<double> weight(static_cast<size_t>(K), 0.0);
    for (const int j : near) {
      const double d = (mesh.V.row(j) - p).norm();
      for (int k = 0; k < K; ++k)
        if (d <= radii[static_cast<size_t>(k)]) {
          sum[static_cast<size_t>(k)] += area[j] * mesh.V.row(j);
          weight[static_cast<size_t>(k)] += area[j];
        }
    }
    for (int k = 0; k < K; ++k) {
      const double w = weight[static_cast<size_t>(k)];
      h(i, k) = w > 0 ? normals.row(i).dot(p - sum[static_cast<size_t>(k)] / w) / radii[static_cast<size_t>(k)] : 0.0;
    }
  });
  return h;
}

NicpResult refine_by_features(const Mesh& start, const Mesh& scan_mesh, const SurfaceIndex& scan, const FeatureRefinementOptions& o) {
  const Eigen::Index n = start.V.rows();
  if (n == 0 || start.F.rows() == 0) throw InputError("a feature refinement needs a mesh with vertices and faces");
  if (o.search_radii.empty() || o.search_radii.size() != o.smoothness.size())
    throw InputError("feature refinement: one smoothness per search radius is needed");
  const Eigen::MatrixXd own = shape_descriptors(start, o.radii, o.threads);
  const Eigen::MatrixXd theirs = shape_descriptors(scan_mesh, o.radii, o.threads);
  const int K = static_cast<int>(o.radii.size());
  Eigen::RowVectorXd inverse_spread2(K);
  for (int k = 0; k < K; ++k) inverse_spread2[k] = 1.0 / std::pow(robust_spread(theirs.col(k)), 2);
  const std::vector<bool>& scan_boundary = scan.boundary_vertices();
  const double widest = *std::max_element(o.search_radii.begin(), o.search_radii.end());
  const RadiusGrid grid(scan_mesh.V, widest);

  const std::vector<std::pair<int, int>> edges = unique_edge_pairs(start.F);
  const double cos_limit = std::cos(o.max_normal_angle_degrees * M_PI / 180.0);

  Vertices u = Vertices::Zero(n, 3);
  NicpResult r;
  std::vector<char> supported(static_cast<size_t>(n), 0);  // written by the threads (a vector<bool> would race)
  SmoothFieldSolver field(n, edges, "feature refinement");
  for (size_t pass = 0; pass < o.search_radii.size(); ++pass, ++r.iterations) {
    const double R = o.search_radii[pass], alpha = o.smoothness[pass];
    const Vertices x = start.V + u;
    const std::vector<SurfacePoint> hits = scan.closest_all(x, o.threads);
    const double cutoff = std::max(o.reject_factor * median_distance(hits), o.min_cutoff);
    const Vertices normals = vertex_normals(x, start.F);
    Eigen::VectorXd weight(n);
    Vertices target(n, 3);
    parallel_for(n, o.threads, [&](long long i) {
      const SurfacePoint& h = hits[static_cast<size_t>(i)];
      const bool trusted = match_is_trusted(h, normals.row(i), cutoff, cos_limit);
      supported[static_cast<size_t>(i)] = trusted;
      weight[i] = o.floor_weight;
      target.row(i) = start.V.row(i);  // unsupported: towards u = 0
      if (!trusted) return;
      target.row(i) = h.point;
      std::vector<int> near;
      grid.within(h.point, R, near);
      if (near.size() < 3) return;
      // A candidate disc cut by the scan's border pulls inwards whatever the shape: such a vertex only
      // keeps its closest point.
      for (const int j : near)
        if (scan_boundary[static_cast<size_t>(j)]) return;
      std::vector<double> cost(near.size());
      Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(K), mean2 = Eigen::RowVectorXd::Zero(K);
      for (size_t c = 0; c < near.size(); ++c) {
        const Eigen::RowVectorXd d = theirs.row(near[c]);
        mean += d;
        mean2 += d.cwiseProduct(d);
        const double descriptor = (d - own.row(i)).cwiseAbs2().cwiseProduct(inverse_spread2).sum() / K;
        cost[c] = descriptor / o.temperature + (scan_mesh.V.row(near[c]) - h.point).squaredNorm() / (R * R);
      }
      const double count = static_cast<double>(near.size());
      mean /= count;
      const double contrast = ((mean2 / count - mean.cwiseAbs2()).cwiseMax(0.0).cwiseProduct(inverse_spread2)).sum() / K;
      const double lowest = *std::min_element(cost.begin(), cost.end());
      Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
      double total = 0;
      for (size_t c = 0; c < near.size(); ++c) {
        const double w = std::exp(-(cost[c] - lowest));
        sum += w * scan_mesh.V.row(near[c]);
        total += w;
      }
      target.row(i) = sum / total;
      weight[i] = contrast / (1.0 + contrast) + o.floor_weight;
    });
    u = field.solve(weight, alpha, target - start.V);
  }
  r.V = start.V + u;
  r.supported.assign(supported.begin(), supported.end());
  const std::vector<SurfacePoint> hits = scan.closest_all(r.V, o.threads);
  r.distance.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) r.distance[i] = hits[static_cast<size_t>(i)].distance;
  return r;
}

}  // namespace ledvae
