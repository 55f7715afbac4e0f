#include "analysis/geometry/spirals.h"

#include <algorithm>
#include <map>
#include <numeric>
#include <set>

#include "analysis/core/errors.h"

namespace ledvae {

std::vector<std::vector<int>> ordered_one_rings(const Mesh& mesh) {
  const int n = mesh.vertex_count();
  // For each vertex v, each face (v, a, b) in winding order says: after a comes b.
  std::vector<std::vector<std::pair<int, int>>> successor(static_cast<size_t>(n));
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      successor[mesh.F(f, c)].emplace_back(mesh.F(f, (c + 1) % 3), mesh.F(f, (c + 2) % 3));
  std::vector<std::vector<int>> rings(static_cast<size_t>(n));
  for (int v = 0; v < n; ++v) {
    std::map<int, int> next;
    std::set<int> has_predecessor;
    for (const auto& [a, b] : successor[v]) {
      if (!next.emplace(a, b).second)
        throw InputError("vertex " + std::to_string(v) + " is not manifold (edge to " + std::to_string(a) +
                         " is used twice in the same direction)");
      has_predecessor.insert(b);
    }
    if (next.empty()) continue;
    int start = -1;
    for (const auto& [a, b] : next)
      if (!has_predecessor.count(a)) { start = a; break; }  // boundary: the fan's first neighbour
    const bool boundary = start >= 0;
    if (!boundary) start = next.begin()->first;              // interior: the smallest neighbour
    std::vector<int>& ring = rings[v];
    int current = start;
    for (;;) {
      ring.push_back(current);
      auto it = next.find(current);
      if (it == next.end()) break;                           // end of a boundary fan
      current = it->second;
      if (current == start) break;                           // closed the interior cycle
    }
    const size_t neighbours = boundary ? next.size() + 1 : next.size();
    if (ring.size() != neighbours)
      throw InputError("vertex " + std::to_string(v) + " is not manifold (its faces form more than one fan)");
  }
  return rings;
}

Spirals compute_spirals(const Mesh& mesh, int length, int dilation) {
  const int n = mesh.vertex_count(), want = length * dilation;
  const std::vector<std::vector<int>> rings = ordered_one_rings(mesh);
  Spirals spirals(n, length);
  std::vector<char> in_last(static_cast<size_t>(n), 0), taken(static_cast<size_t>(n), 0);
  for (int v = 0; v < n; ++v) {
    std::vector<int> spiral = {v};
    taken[v] = 1;
    // next_ring(last): for each a in last, its ring after the first neighbour in `last`, then its ring
    // from the start up to that neighbour; new vertices only (not in last, spiral or the result).
    auto next_ring = [&](const std::vector<int>& last) {
      for (int a : last) in_last[a] = 1;
      std::vector<int> result;
      auto consider = [&](int u) {
        if (!in_last[u] && !taken[u]) { taken[u] = 2; result.push_back(u); }
      };
      for (int a : last) {
        const auto& ring = rings[a];
        size_t first = ring.size();
        for (size_t k = 0; k < ring.size(); ++k)
          if (in_last[ring[k]]) { first = k; break; }
        for (size_t k = first + 1; k < ring.size(); ++k) consider(ring[k]);
        for (size_t k = 0; k < first && k < ring.size(); ++k) consider(ring[k]);
      }
      for (int a : last) in_last[a] = 0;
      for (int u : result) taken[u] = 0;
      return result;
    };
    std::vector<int> last = rings[v];
    for (int u : last) taken[u] = 1;
    std::vector<int> next = next_ring(last);
    spiral.insert(spiral.end(), last.begin(), last.end());
    while (static_cast<int>(spiral.size() + next.size()) < want && !next.empty()) {
      last = next;
      for (int u : last) taken[u] = 1;
      next = next_ring(last);
      spiral.insert(spiral.end(), last.begin(), last.end());
    }
    for (int u : spiral) taken[u] = 0;
    if (!next.empty()) {
      spiral.insert(spiral.end(), next.begin(), next.end());
    } else {
      // Rings exhausted: the want nearest vertices by Euclidean distance (stable: ties by index).
      std::vector<int> order(static_cast<size_t>(n));
      std::iota(order.begin(), order.end(), 0);
      const auto p = mesh.V.row(v);
      const int count = std::min(want, n);
      std::partial_sort(order.begin(), order.begin() + count, order.end(), [&](int a, int b) {
        const double da = (mesh.V.row(a) - p).squaredNorm(), db = (mesh.V.row(b) - p).squaredNorm();
        return da < db || (da == db && a < b);
      });
      spiral.assign(order.begin(), order.begin() + count);
      while (static_cast<int>(spiral.size()) < want) spiral.push_back(spiral.back());
    }
    for (int k = 0; k < length; ++k) spirals(v, k) = spiral[static_cast<size_t>(k) * dilation];
  }
  return spirals;
}

}  // namespace ledvae
