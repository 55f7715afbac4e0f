#include "analysis/geometry/graph.h"

#include <algorithm>
#include <deque>

#include <algorithm>
#include <unordered_map>

namespace ledvae {

std::vector<std::pair<int, int>> unique_edge_pairs(const Faces& faces) {
  std::vector<std::pair<int, int>> edges;
  edges.reserve(static_cast<size_t>(faces.rows()) * 3);
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = faces(f, c), b = faces(f, (c + 1) % 3);
      if (a == b) continue;
      edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return edges;
}

Edges unique_edges(const Faces& faces) {
  const std::vector<std::pair<int, int>> edges = unique_edge_pairs(faces);
  Edges out(static_cast<Eigen::Index>(edges.size()), 2);
  for (size_t e = 0; e < edges.size(); ++e) out.row(static_cast<Eigen::Index>(e)) << edges[e].first, edges[e].second;
  return out;
}

Adjacency adjacency_from_edges(const Edges& edges, int vertex_count) {
  Adjacency a;
  a.offsets.assign(static_cast<size_t>(vertex_count) + 1, 0);
  for (Eigen::Index e = 0; e < edges.rows(); ++e) {
    ++a.offsets[edges(e, 0) + 1];
    ++a.offsets[edges(e, 1) + 1];
  }
  for (int v = 0; v < vertex_count; ++v) a.offsets[v + 1] += a.offsets[v];
  a.neighbours.resize(static_cast<size_t>(a.offsets.back()));
  std::vector<int> fill(a.offsets.begin(), a.offsets.end() - 1);
  for (Eigen::Index e = 0; e < edges.rows(); ++e) {
    a.neighbours[fill[edges(e, 0)]++] = edges(e, 1);
    a.neighbours[fill[edges(e, 1)]++] = edges(e, 0);
  }
  for (int v = 0; v < vertex_count; ++v)
    std::sort(a.neighbours.begin() + a.offsets[v], a.neighbours.begin() + a.offsets[v + 1]);
  return a;
}

std::vector<int> subgraph_components(const std::vector<int>& vertices, const Adjacency& adjacency,
                                     int* component_count) {
  std::unordered_map<int, int> local;
  local.reserve(vertices.size() * 2);
  for (size_t i = 0; i < vertices.size(); ++i) local.emplace(vertices[i], static_cast<int>(i));
  std::vector<int> label(vertices.size(), -1);
  std::vector<int> stack;
  int count = 0;
  for (size_t seed = 0; seed < vertices.size(); ++seed) {
    if (label[seed] >= 0) continue;
    label[seed] = count;
    stack.assign(1, static_cast<int>(seed));
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      for (const int* n = adjacency.begin(vertices[i]); n != adjacency.end(vertices[i]); ++n) {
        auto it = local.find(*n);
        if (it != local.end() && label[it->second] < 0) {
          label[it->second] = count;
          stack.push_back(it->second);
        }
      }
    }
    ++count;
  }
  if (component_count) *component_count = count;
  return label;
}

std::vector<int> hops_to_outside(const std::vector<char>& inside, const Adjacency& adjacency) {
  const int n = adjacency.vertex_count();
  std::vector<int> hops(static_cast<size_t>(n), -1);
  std::deque<int> queue;
  for (int v = 0; v < n; ++v)
    if (!inside[v]) { hops[v] = 0; queue.push_back(v); }
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop_front();
    for (const int* u = adjacency.begin(v); u != adjacency.end(v); ++u)
      if (hops[*u] < 0) { hops[*u] = hops[v] + 1; queue.push_back(*u); }
  }
  for (int& h : hops)
    if (h < 0) h = n;
  return hops;
}

Eigen::VectorXd border_fade(const std::vector<int>& vertices, const Adjacency& adjacency, int fade_hops) {
  std::vector<char> inside(static_cast<size_t>(adjacency.vertex_count()), 0);
  for (int v : vertices) inside[static_cast<size_t>(v)] = 1;
  const std::vector<int> hops = hops_to_outside(inside, adjacency);
  Eigen::VectorXd w(static_cast<Eigen::Index>(vertices.size()));
  for (size_t i = 0; i < vertices.size(); ++i) {
    const double x = std::min(1.0, hops[static_cast<size_t>(vertices[i])] / static_cast<double>(std::max(1, fade_hops)));
    w[static_cast<Eigen::Index>(i)] = x * x * (3 - 2 * x);
  }
  return w;
}

}  // namespace ledvae
