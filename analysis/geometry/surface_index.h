// Closest points on a triangle surface (a CGAL AABB tree over V x 3, F x 3): for a query q, the
// nearest surface point c, its face, barycentric weights (c = sum_k b_k V[F(face, k)]), |q - c|, the
// face's unit normal ((v1-v0) x (v2-v0), so it follows the winding), and whether c lies on the
// surface's boundary (an edge of only one face: a hole or a crop), where a match is not to be trusted.
#pragma once
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "analysis/geometry/mesh.h"

namespace ledvae {

struct SurfacePoint {
  Eigen::RowVector3d point = Eigen::RowVector3d::Zero();
  Eigen::RowVector3d normal = Eigen::RowVector3d::Zero();
  Eigen::RowVector3d barycentric = Eigen::RowVector3d::Zero();
  int face = -1;
  double distance = 0;
  bool on_boundary = false;
};

class SurfaceIndex {
 public:
  // The surface must have at least one face; faces index V. Degenerate faces are kept (normal 0).
  SurfaceIndex(const Vertices& V, const Faces& F);
  ~SurfaceIndex();
  SurfaceIndex(const SurfaceIndex&) = delete;
  SurfaceIndex& operator=(const SurfaceIndex&) = delete;

  SurfacePoint closest(const Eigen::RowVector3d& query) const;
  // One per row of `queries`, on `threads` threads (the tree is read-only once built).
  std::vector<SurfacePoint> closest_all(const Vertices& queries, int threads = 1) const;
  // Whether the segment from `from` to `to` (end points included) meets any face: a blocked line of sight.
  bool segment_blocked(const Eigen::RowVector3d& from, const Eigen::RowVector3d& to) const;

  const Vertices& vertices() const;
  const Faces& faces() const;
  // Per vertex: whether it lies on a boundary edge.
  const std::vector<bool>& boundary_vertices() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The median (upper, for an even count) of the hits' distances; 0 without hits.
double median_distance(const std::vector<SurfacePoint>& hits);

// Edges used by exactly one face, as (a, b) pairs with a < b.
std::vector<std::pair<int, int>> boundary_edges(const Faces& F);

}  // namespace ledvae
