#include "analysis/synthetic/raw_scan.h"

#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"
#include "analysis/geometry/normals.h"
#include "analysis/geometry/surface_index.h"

namespace ledvae {

namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;

double surface_area(const Mesh& m) {
  double area = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    area += 0.5 * (m.V.row(m.F(f, 1)) - m.V.row(m.F(f, 0))).cross(m.V.row(m.F(f, 2)) - m.V.row(m.F(f, 0))).norm();
  return area;
}

// Keeps the faces for which keep(face) holds, then drops the vertices no face uses.
template <class Keep>
Mesh keep_faces(const Mesh& m, Keep keep) {
  std::vector<int> index(static_cast<size_t>(m.V.rows()), -1);
  std::vector<Eigen::Index> faces;
  int vertices = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    if (!keep(f)) continue;
    faces.push_back(f);
    for (int k = 0; k < 3; ++k)
      if (index[static_cast<size_t>(m.F(f, k))] < 0) index[static_cast<size_t>(m.F(f, k))] = vertices++;
  }
  Mesh out;
  out.V.resize(vertices, 3);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i)
    if (index[static_cast<size_t>(i)] >= 0) out.V.row(index[static_cast<size_t>(i)]) = m.V.row(i);
  out.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t k = 0; k < faces.size(); ++k)
    for (int c = 0; c < 3; ++c) out.F(static_cast<Eigen::Index>(k), c) = index[static_cast<size_t>(m.F(faces[k], c))];
  return out;
}

Eigen::RowVector3d face_centre(const Mesh& m, Eigen::Index f) {
  return (m.V.row(m.F(f, 0)) + m.V.row(m.F(f, 1)) + m.V.row(m.F(f, 2))) / 3.0;
}

// Six times the signed volume enclosed (positive when the faces wind counter-clockwise seen from outside).
double signed_volume6(const Mesh& m) {
  double v = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) v += m.V.row(m.F(f, 0)).dot(m.V.row(m.F(f, 1)).cross(m.V.row(m.F(f, 2))));
  return v;
}

}  // namespace

std::vector<bool> visible_faces(const Mesh& mesh, int views) {
  std::vector<bool> seen(static_cast<size_t>(mesh.F.rows()), false);
  if (views <= 0 || mesh.F.rows() == 0) return seen;
  const SurfaceIndex surface(mesh.V, mesh.F);
  const Eigen::RowVector3d low = mesh.V.colwise().minCoeff(), high = mesh.V.colwise().maxCoeff();
  const Eigen::RowVector3d centre = 0.5 * (low + high);
  const double diagonal = (high - low).norm(), start_offset = 1e-6 * diagonal;
  const double outward = signed_volume6(mesh) >= 0 ? 1.0 : -1.0;
  const double golden_angle = M_PI * (3.0 - std::sqrt(5.0));
  std::vector<Eigen::RowVector3d> cameras;
  for (int k = 0; k < views; ++k) {
    const double z = 1.0 - (2.0 * k + 1.0) / views, r = std::sqrt(std::max(0.0, 1.0 - z * z));
    cameras.push_back(centre + 2.0 * diagonal * Eigen::RowVector3d(r * std::cos(golden_angle * k), r * std::sin(golden_angle * k), z));
  }
  const double min_cos = std::cos(84.0 * M_PI / 180.0);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::RowVector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
    const Eigen::RowVector3d n = outward * (b - a).cross(c - a), p = (a + b + c) / 3.0;
    if (n.squaredNorm() <= 0) continue;
    for (const Eigen::RowVector3d& camera : cameras) {
      const Eigen::RowVector3d sight = (camera - p).normalized();
      if (sight.dot(n.normalized()) < min_cos) continue;
      if (!surface.segment_blocked(p + start_offset * sight, camera)) {
        seen[static_cast<size_t>(f)] = true;
        break;
      }
    }
  }
  return seen;
}

Mesh remesh_isotropic(const Mesh& mesh, int vertices) {
  if (vertices < 4) throw UsageError("a re-mesh needs at least 4 vertices");
  SurfaceMesh sm;
  std::vector<SurfaceMesh::Vertex_index> handle;
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) handle.push_back(sm.add_vertex({mesh.V(i, 0), mesh.V(i, 1), mesh.V(i, 2)}));
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    if (sm.add_face(handle[mesh.F(f, 0)], handle[mesh.F(f, 1)], handle[mesh.F(f, 2)]) == SurfaceMesh::null_face())
      throw InputError("re-meshing: face " + std::to_string(f) + " is not manifold");
  // A triangulated surface with N vertices has about 2N faces of area sqrt(3)/4 e^2.
  const double edge = std::sqrt(2.0 * surface_area(mesh) / (std::sqrt(3.0) * vertices));
  CGAL::Polygon_mesh_processing::isotropic_remeshing(faces(sm), edge, sm,
                                                     CGAL::parameters::number_of_iterations(3).protect_constraints(false).number_of_relaxation_steps(0));
  sm.collect_garbage();
  Mesh out;
  out.V.resize(static_cast<Eigen::Index>(sm.number_of_vertices()), 3);
  std::vector<int> index(sm.num_vertices(), -1);
  int k = 0;
  for (const auto v : sm.vertices()) {
    const auto& p = sm.point(v);
    out.V.row(k) << p.x(), p.y(), p.z();
    index[v.idx()] = k++;
  }
  out.F.resize(static_cast<Eigen::Index>(sm.number_of_faces()), 3);
  Eigen::Index f = 0;
  for (const auto face : sm.faces()) {
    int c = 0;
    for (const auto v : CGAL::vertices_around_face(sm.halfedge(face), sm)) out.F(f, c++) = index[v.idx()];
    ++f;
  }
  return out;
}

SimulatedScan simulate_scan(const Mesh& truth, const ScanSimulation& o) {
  Rng rng(o.seed);
  Mesh m = o.vertices > 0 ? remesh_isotropic(truth, o.vertices) : Mesh{truth.V, truth.F, {}};
  if (o.views > 0) {
    const std::vector<bool> seen = visible_faces(m, o.views);
    m = keep_faces(m, [&](Eigen::Index f) { return seen[static_cast<size_t>(f)]; });
  }
  if (o.noise > 0) {
    const Vertices normals = vertex_normals(m.V, m.F);
    for (Eigen::Index i = 0; i < m.V.rows(); ++i) m.V.row(i) += o.noise * rng.normal() * normals.row(i);
  }
  const double r2 = o.hole_radius * o.hole_radius;
  for (int h = 0; h < o.holes && o.hole_radius > 0; ++h) {
    const Eigen::RowVector3d centre = m.V.row(static_cast<Eigen::Index>(rng.below(static_cast<std::uint64_t>(m.V.rows()))));
    m = keep_faces(m, [&](Eigen::Index f) { return (face_centre(m, f) - centre).squaredNorm() > r2; });
  }
  if (o.remove_fraction > 0) {
    // The faces nearest one random vertex, until their area is the share asked.
    const Eigen::RowVector3d centre = m.V.row(static_cast<Eigen::Index>(rng.below(static_cast<std::uint64_t>(m.V.rows()))));
    std::vector<Eigen::Index> order(static_cast<size_t>(m.F.rows()));
    std::iota(order.begin(), order.end(), 0);
    std::vector<double> d(order.size());
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) d[static_cast<size_t>(f)] = (face_centre(m, f) - centre).squaredNorm();
    std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return d[a] < d[b]; });
    const double goal = o.remove_fraction * surface_area(m);
    std::vector<bool> removed(order.size(), false);
    double area = 0;
    for (const Eigen::Index f : order) {
      if (area >= goal) break;
      area += 0.5 * (m.V.row(m.F(f, 1)) - m.V.row(m.F(f, 0))).cross(m.V.row(m.F(f, 2)) - m.V.row(m.F(f, 0))).norm();
      removed[static_cast<size_t>(f)] = true;
    }
    m = keep_faces(m, [&](Eigen::Index f) { return !removed[static_cast<size_t>(f)]; });
  }
  if (o.crop_fraction > 0) {
    const double low = m.V.col(o.crop_axis).minCoeff(), high = m.V.col(o.crop_axis).maxCoeff();
    const double cut = low + o.crop_fraction * (high - low);
    m = keep_faces(m, [&](Eigen::Index f) { return face_centre(m, f)[o.crop_axis] > cut; });
  }
  if (m.F.rows() == 0) throw UsageError("the simulated scan has no faces left (holes or crop too large)");
  if (o.shuffle) {
    std::vector<int> order(static_cast<size_t>(m.V.rows()));
    std::iota(order.begin(), order.end(), 0);
    for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
    Mesh shuffled;
    shuffled.V.resize(m.V.rows(), 3);
    std::vector<int> new_index(order.size());
    for (size_t k = 0; k < order.size(); ++k) {
      shuffled.V.row(static_cast<Eigen::Index>(k)) = m.V.row(order[k]);
      new_index[static_cast<size_t>(order[k])] = static_cast<int>(k);
    }
    std::vector<int> face_order(static_cast<size_t>(m.F.rows()));
    std::iota(face_order.begin(), face_order.end(), 0);
    for (size_t i = face_order.size(); i > 1; --i) std::swap(face_order[i - 1], face_order[rng.below(i)]);
    shuffled.F.resize(m.F.rows(), 3);
    for (size_t k = 0; k < face_order.size(); ++k)
      for (int c = 0; c < 3; ++c) shuffled.F(static_cast<Eigen::Index>(k), c) = new_index[static_cast<size_t>(m.F(face_order[k], c))];
    m = std::move(shuffled);
  }
  SimulatedScan s;
  const Eigen::RowVector3d centre = truth.V.colwise().mean();
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(o.rotation_degrees[2] * M_PI / 180, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(o.rotation_degrees[1] * M_PI / 180, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(o.rotation_degrees[0] * M_PI / 180, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  s.motion.rotation = R;
  s.motion.scale = o.scale;
  s.motion.translation = centre - o.scale * centre * R.transpose() + o.translation;
  m.V = apply_alignment(s.motion, m.V);
  s.scan = std::move(m);
  return s;
}

ScanLandmarks landmarks_on_scan(const Mesh& truth, const Alignment& motion, const TemplateLandmarks& landmarks, double noise,
                                std::uint64_t seed) {
  ScanLandmarks out;
  out.names = landmarks.names;
  out.points.resize(static_cast<Eigen::Index>(landmarks.vertices.size()), 3);
  Rng rng = Rng::stream(seed, 1ULL << 43);
  for (size_t k = 0; k < landmarks.vertices.size(); ++k) {
    Eigen::RowVector3d p = truth.V.row(landmarks.vertices[k]);
    if (noise > 0) p += noise * Eigen::RowVector3d(rng.normal(), rng.normal(), rng.normal());
    out.points.row(static_cast<Eigen::Index>(k)) = p;
  }
  out.points = apply_alignment(motion, out.points);
  return out;
}

}  // namespace ledvae
