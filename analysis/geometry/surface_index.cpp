#include "analysis/geometry/surface_index.h"

#include <Eigen/Geometry>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <map>
#include <set>

#include "analysis/core/errors.h"
#include "analysis/core/parallel.h"

namespace ledvae {

namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Triangle = Kernel::Triangle_3;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, std::vector<Triangle>::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

Kernel::Point_3 cgal_point(const Eigen::RowVector3d& p) { return {p[0], p[1], p[2]}; }

// Weights of p (on or near the triangle's plane) with respect to its corners.
Eigen::RowVector3d barycentric_of(const Eigen::RowVector3d& p, const Eigen::RowVector3d& t0, const Eigen::RowVector3d& t1,
                                  const Eigen::RowVector3d& t2) {
  const Eigen::RowVector3d u = t1 - t0, v = t2 - t0, n = u.cross(v), w = p - t0;
  const double nn = n.dot(n);
  if (nn <= 0) return {1.0, 0.0, 0.0};
  const double gamma = u.cross(w).dot(n) / nn, beta = w.cross(v).dot(n) / nn;
  return {1.0 - beta - gamma, beta, gamma};
}

std::pair<int, int> edge_key(int a, int b) { return a < b ? std::make_pair(a, b) : std::make_pair(b, a); }
}  // namespace

std::vector<std::pair<int, int>> boundary_edges(const Faces& F) {
  std::map<std::pair<int, int>, int> uses;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) ++uses[edge_key(F(f, k), F(f, (k + 1) % 3))];
  std::vector<std::pair<int, int>> out;
  for (const auto& [edge, count] : uses)
    if (count == 1) out.push_back(edge);
  return out;
}

double median_distance(const std::vector<SurfacePoint>& hits) {
  if (hits.empty()) return 0;
  std::vector<double> d(hits.size());
  for (size_t i = 0; i < hits.size(); ++i) d[i] = hits[i].distance;
  const auto middle = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), middle, d.end());
  return *middle;
}

struct SurfaceIndex::Impl {
  Vertices V;
  Faces F;
  std::vector<Triangle> triangles;
  std::vector<Eigen::RowVector3d> normals;
  std::set<std::pair<int, int>> border;
  std::vector<bool> border_vertex;
  std::unique_ptr<Tree> tree;
};

SurfaceIndex::SurfaceIndex(const Vertices& V, const Faces& F) : impl_(std::make_unique<Impl>()) {
  if (F.rows() == 0) throw InputError("a surface for closest-point queries needs at least one face");
  impl_->V = V;
  impl_->F = F;
  impl_->triangles.reserve(static_cast<size_t>(F.rows()));
  impl_->normals.reserve(static_cast<size_t>(F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::RowVector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    impl_->triangles.emplace_back(cgal_point(a), cgal_point(b), cgal_point(c));
    const Eigen::RowVector3d n = (b - a).cross(c - a);
    const double length = n.norm();
    impl_->normals.push_back(length > 0 ? Eigen::RowVector3d(n / length) : Eigen::RowVector3d::Zero());
  }
  impl_->border_vertex.assign(static_cast<size_t>(V.rows()), false);
  for (const auto& e : boundary_edges(F)) {
    impl_->border.insert(e);
    impl_->border_vertex[static_cast<size_t>(e.first)] = impl_->border_vertex[static_cast<size_t>(e.second)] = true;
  }
  impl_->tree = std::make_unique<Tree>(impl_->triangles.cbegin(), impl_->triangles.cend());
  impl_->tree->accelerate_distance_queries();
}

SurfaceIndex::~SurfaceIndex() = default;

SurfacePoint SurfaceIndex::closest(const Eigen::RowVector3d& query) const {
  const auto hit = impl_->tree->closest_point_and_primitive(cgal_point(query));
  SurfacePoint s;
  s.face = static_cast<int>(hit.second - impl_->triangles.cbegin());
  s.point = {hit.first.x(), hit.first.y(), hit.first.z()};
  s.distance = (s.point - query).norm();
  s.normal = impl_->normals[static_cast<size_t>(s.face)];
  const auto& F = impl_->F;
  const auto& V = impl_->V;
  s.barycentric = barycentric_of(s.point, V.row(F(s.face, 0)), V.row(F(s.face, 1)), V.row(F(s.face, 2)));
  // The closest point of a query outside the triangle's prism is clamped onto an edge (one weight
  // zero) or a corner (two zero); it is on the boundary when that edge or corner is.
  constexpr double on_edge = 1e-7;
  for (int k = 0; k < 3 && !s.on_boundary; ++k) {
    const int a = F(s.face, (k + 1) % 3), b = F(s.face, (k + 2) % 3);
    if (s.barycentric[k] < on_edge && impl_->border.count(edge_key(a, b))) s.on_boundary = true;
    if (s.barycentric[k] > 1.0 - on_edge && impl_->border_vertex[static_cast<size_t>(F(s.face, k))]) s.on_boundary = true;
  }
  return s;
}

bool SurfaceIndex::segment_blocked(const Eigen::RowVector3d& from, const Eigen::RowVector3d& to) const {
  return impl_->tree->do_intersect(Kernel::Segment_3(cgal_point(from), cgal_point(to)));
}

std::vector<SurfacePoint> SurfaceIndex::closest_all(const Vertices& queries, int threads) const {
  std::vector<SurfacePoint> out(static_cast<size_t>(queries.rows()));
  parallel_for(queries.rows(), threads, [&](long long i) { out[static_cast<size_t>(i)] = closest(queries.row(i)); });
  return out;
}

const Vertices& SurfaceIndex::vertices() const { return impl_->V; }
const Faces& SurfaceIndex::faces() const { return impl_->F; }
const std::vector<bool>& SurfaceIndex::boundary_vertices() const { return impl_->border_vertex; }

}  // namespace ledvae
