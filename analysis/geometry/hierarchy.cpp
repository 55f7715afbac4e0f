#include "analysis/geometry/hierarchy.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <queue>
#include <stdexcept>

#include "analysis/core/errors.h"
#include "analysis/geometry/graph.h"
#include "analysis/geometry/surface_index.h"

namespace ledvae {
namespace {

using Quadric = Eigen::Matrix4d;

// Indexed triangle mesh with incidence lists, for collapsing.
class CollapsibleMesh {
 public:
  explicit CollapsibleMesh(const Mesh& m) : faces_(m.F.rows()), alive_(m.F.rows(), 1), incident_(m.V.rows()) {
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      faces_[f] = {m.F(f, 0), m.F(f, 1), m.F(f, 2)};
      for (int c = 0; c < 3; ++c) incident_[m.F(f, c)].push_back(static_cast<int>(f));
    }
  }
  std::vector<int> neighbours(int v) const {
    std::vector<int> out;
    for (int f : incident_[v])
      for (int c : faces_[f])
        if (c != v) out.push_back(c);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }
  // Apex vertices of the faces containing edge (a, b).
  std::vector<int> apexes(int a, int b) const {
    std::vector<int> out;
    for (int f : incident_[a]) {
      const auto& t = faces_[f];
      if (t[0] != b && t[1] != b && t[2] != b) continue;
      for (int c : t)
        if (c != a && c != b) out.push_back(c);
    }
    return out;
  }
  bool is_boundary_vertex(int v) const {
    for (int u : neighbours(v))
      if (apexes(v, u).size() == 1) return true;
    return false;
  }
  // Link condition (Dey et al.): the common neighbours of a and b are exactly the apexes of ab, no
  // edge lies in both links, and two boundary vertices are joined only by a boundary edge.
  bool may_collapse(int a, int b) const {
    const std::vector<int> ap = apexes(a, b);
    if (ap.empty() || ap.size() > 2) return false;
    const std::vector<int> na = neighbours(a), nb = neighbours(b);
    std::vector<int> common;
    std::set_intersection(na.begin(), na.end(), nb.begin(), nb.end(), std::back_inserter(common));
    std::vector<int> sorted_apexes = ap;
    std::sort(sorted_apexes.begin(), sorted_apexes.end());
    if (common != sorted_apexes) return false;
    if (ap.size() == 2) {  // faces (a, c, d) and (b, c, d) both present: a tetrahedron cap would fold
      const std::vector<int> cd = apexes(ap[0], ap[1]);
      if (std::count(cd.begin(), cd.end(), a) && std::count(cd.begin(), cd.end(), b)) return false;
    }
    if (ap.size() == 2 && is_boundary_vertex(a) && is_boundary_vertex(b)) return false;
    if (na.size() + nb.size() <= 6) return false;  // would leave fewer than a tetrahedron around
    return true;
  }
  // Removes `gone`, moving its faces to `keep`; faces containing both disappear.
  void collapse(int keep, int gone) {
    for (int f : incident_[gone]) {
      if (!alive_[f]) continue;
      auto& t = faces_[f];
      if (t[0] == keep || t[1] == keep || t[2] == keep) {
        alive_[f] = 0;
        for (int c : t)
          if (c != gone) incident_[c].erase(std::remove(incident_[c].begin(), incident_[c].end(), f), incident_[c].end());
      } else {
        for (int& c : t)
          if (c == gone) c = keep;
        incident_[keep].push_back(f);
      }
    }
    incident_[gone].clear();
  }
  Mesh compacted(const Mesh& original, std::vector<int>* kept) const {
    std::vector<int> used;
    for (size_t f = 0; f < faces_.size(); ++f)
      if (alive_[f]) used.insert(used.end(), faces_[f].begin(), faces_[f].end());
    std::sort(used.begin(), used.end());
    used.erase(std::unique(used.begin(), used.end()), used.end());
    std::vector<int> index(original.V.rows(), -1);
    for (size_t k = 0; k < used.size(); ++k) index[used[k]] = static_cast<int>(k);
    Mesh out;
    out.V.resize(static_cast<Eigen::Index>(used.size()), 3);
    for (size_t k = 0; k < used.size(); ++k) out.V.row(static_cast<Eigen::Index>(k)) = original.V.row(used[k]);
    if (original.has_colours()) {
      out.C.resize(out.V.rows(), 4);
      for (size_t k = 0; k < used.size(); ++k) out.C.row(static_cast<Eigen::Index>(k)) = original.C.row(used[k]);
    }
    std::vector<std::array<int, 3>> remaining;
    for (size_t f = 0; f < faces_.size(); ++f)
      if (alive_[f]) remaining.push_back({index[faces_[f][0]], index[faces_[f][1]], index[faces_[f][2]]});
    out.F.resize(static_cast<Eigen::Index>(remaining.size()), 3);
    for (size_t f = 0; f < remaining.size(); ++f)
      out.F.row(static_cast<Eigen::Index>(f)) << remaining[f][0], remaining[f][1], remaining[f][2];
    *kept = used;
    return out;
  }

 private:
  std::vector<std::array<int, 3>> faces_;
  std::vector<char> alive_;
  std::vector<std::vector<int>> incident_;
};

double quadric_error(const Quadric& q, const Eigen::RowVector3d& p) {
  const Eigen::Vector4d h(p[0], p[1], p[2], 1.0);
  return h.dot(q * h);
}

Eigen::SparseMatrix<double> up_matrix(const Mesh& fine, const Mesh& coarse, const std::vector<int>& kept) {
  const SurfaceIndex surface(coarse.V, coarse.F);
  std::vector<int> coarse_of(static_cast<size_t>(fine.V.rows()), -1);
  for (size_t k = 0; k < kept.size(); ++k) coarse_of[kept[k]] = static_cast<int>(k);
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(static_cast<size_t>(fine.V.rows()) * 3);
  for (Eigen::Index p = 0; p < fine.V.rows(); ++p) {
    if (coarse_of[p] >= 0) {
      entries.emplace_back(static_cast<int>(p), coarse_of[p], 1.0);
      continue;
    }
    const SurfacePoint hit = surface.closest(fine.V.row(p));
    for (int k = 0; k < 3; ++k) entries.emplace_back(static_cast<int>(p), coarse.F(hit.face, k), hit.barycentric[k]);
  }
  Eigen::SparseMatrix<double> U(fine.V.rows(), coarse.V.rows());
  U.setFromTriplets(entries.begin(), entries.end());
  return U;
}

}  // namespace

HierarchyLevel simplify_level(const Mesh& mesh, int factor) {
  if (factor < 1) throw UsageError("sampling factors must be at least 1");
  const int n = mesh.vertex_count();
  std::vector<Quadric> quadric(static_cast<size_t>(n), Quadric::Zero());
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::RowVector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
    Eigen::RowVector3d normal = (b - a).cross(c - a);
    const double length = normal.norm();
    if (length == 0) continue;
    normal /= length;
    const Eigen::Vector4d plane(normal[0], normal[1], normal[2], -normal.dot(a));
    for (int k = 0; k < 3; ++k) quadric[mesh.F(f, k)] += plane * plane.transpose();
  }
  // Candidate edges in sorted (i < j) order; the heap breaks ties on the smaller edge id.
  std::vector<std::pair<int, int>> edges = unique_edge_pairs(mesh.F);  // rewritten as vertices merge
  std::vector<std::vector<int>> edges_of(static_cast<size_t>(n));
  for (size_t e = 0; e < edges.size(); ++e) {
    edges_of[edges[e].first].push_back(static_cast<int>(e));
    edges_of[edges[e].second].push_back(static_cast<int>(e));
  }
  auto cost = [&](int i, int j) {
    const Quadric q = quadric[i] + quadric[j];
    return std::min(quadric_error(q, mesh.V.row(i)), quadric_error(q, mesh.V.row(j)));
  };
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap;
  for (size_t e = 0; e < edges.size(); ++e) heap.emplace(cost(edges[e].first, edges[e].second), static_cast<int>(e));

  CollapsibleMesh work(mesh);
  HierarchyLevel level;
  level.target_vertices = (n + factor - 1) / factor;
  int remaining = n;
  // Edges refused by the link condition may become collapsible once their neighbourhood changes:
  // they are retried in further rounds until a round collapses nothing.
  std::vector<int> refused;
  for (;;) {
    int collapsed_this_round = 0;
    while (remaining > level.target_vertices && !heap.empty()) {
      const auto [popped, e] = heap.top();
      heap.pop();
      const int i = edges[e].first, j = edges[e].second;
      if (i == j) continue;
      const double now = cost(i, j);
      if (now > popped) {
        heap.emplace(now, e);
        continue;
      }
      if (!work.may_collapse(i, j)) {
        refused.push_back(e);
        continue;
      }
      const Quadric q = quadric[i] + quadric[j];
      const bool keep_i = quadric_error(q, mesh.V.row(i)) < quadric_error(q, mesh.V.row(j));
      const int keep = keep_i ? i : j, gone = keep_i ? j : i;
      work.collapse(keep, gone);
      quadric[keep] = q;
      for (int other : edges_of[gone]) {
        auto& [a, b] = edges[other];
        if (a == gone) a = keep;
        if (b == gone) b = keep;
        if (a > b) std::swap(a, b);
        edges_of[keep].push_back(other);
      }
      edges_of[gone].clear();
      --remaining;
      ++collapsed_this_round;
    }
    if (remaining <= level.target_vertices || collapsed_this_round == 0 || refused.empty()) break;
    for (int e : refused)
      if (edges[e].first != edges[e].second) heap.emplace(cost(edges[e].first, edges[e].second), e);
    refused.clear();
  }
  level.mesh = work.compacted(mesh, &level.kept);
  level.up = up_matrix(mesh, level.mesh, level.kept);
  return level;
}

Hierarchy build_hierarchy(const Mesh& template_mesh, const std::vector<int>& factors) {
  Hierarchy h;
  Mesh base;
  base.V = template_mesh.V;
  base.F = template_mesh.F;
  base.C = template_mesh.C;
  h.meshes.push_back(base);
  for (int factor : factors) {
    h.levels.push_back(simplify_level(h.meshes.back(), factor));
    h.meshes.push_back(h.levels.back().mesh);
  }
  return h;
}

bool is_manifold(const Mesh& mesh) {
  std::map<std::pair<int, int>, int> uses;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = mesh.F(f, c), b = mesh.F(f, (c + 1) % 3);
      if (a == b) return false;
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  for (const auto& [edge, count] : uses)
    if (count > 2) return false;
  // Each vertex: its incident faces are connected through shared edges (a single fan).
  std::vector<std::vector<int>> incident(static_cast<size_t>(mesh.V.rows()));
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) incident[mesh.F(f, c)].push_back(static_cast<int>(f));
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
    const auto& fan = incident[v];
    if (fan.empty()) continue;
    std::vector<char> seen(fan.size(), 0);
    std::vector<size_t> stack = {0};
    seen[0] = 1;
    size_t reached = 1;
    while (!stack.empty()) {
      const size_t a = stack.back();
      stack.pop_back();
      for (size_t b = 0; b < fan.size(); ++b) {
        if (seen[b]) continue;
        int shared = 0;
        for (int x = 0; x < 3; ++x)
          for (int y = 0; y < 3; ++y) shared += mesh.F(fan[a], x) == mesh.F(fan[b], y);
        if (shared >= 2) {
          seen[b] = 1;
          ++reached;
          stack.push_back(b);
        }
      }
    }
    if (reached != fan.size()) return false;
  }
  return true;
}

}  // namespace ledvae
