// The template's vertex graph: unique undirected edges from the faces (i < j, sorted) and the
// one-ring adjacency in compressed form (neighbours of v sorted ascending). No weights.
#pragma once
#include <Eigen/Core>
#include <utility>
#include <vector>

#include "analysis/geometry/mesh.h"

namespace ledvae {

using Edges = Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>;

struct Adjacency {
  std::vector<int> offsets;     // size N + 1
  std::vector<int> neighbours;  // neighbours of v: [offsets[v], offsets[v+1])
  int vertex_count() const { return static_cast<int>(offsets.size()) - 1; }
  int degree(int v) const { return offsets[v + 1] - offsets[v]; }
  const int* begin(int v) const { return neighbours.data() + offsets[v]; }
  const int* end(int v) const { return neighbours.data() + offsets[v + 1]; }
};

// The three edges of every face, made undirected, sorted and de-duplicated (PyG FaceToEdge).
Edges unique_edges(const Faces& faces);
std::vector<std::pair<int, int>> unique_edge_pairs(const Faces& faces);  // the same edges as pairs (i < j)
Adjacency adjacency_from_edges(const Edges& edges, int vertex_count);

// Connected components of the subgraph induced by `vertices` (ascending global indices).
// Returns one label per local index; components are numbered by their smallest local index.
std::vector<int> subgraph_components(const std::vector<int>& vertices, const Adjacency& adjacency,
                                     int* component_count);

// Hops from each vertex to the nearest vertex outside `inside` (0 outside; N for a vertex whose component
// lies wholly inside, which has no border to fade towards).
std::vector<int> hops_to_outside(const std::vector<char>& inside, const Adjacency& adjacency);

// Per vertex of `vertices` (a region, ascending or not), the weight smoothstep(min(1, h / fade_hops)) of
// its hops h to the nearest vertex outside the region: 0 outside, rising to 1 fade_hops edges inside, so
// that a field multiplied by it moves no vertex outside the region.
Eigen::VectorXd border_fade(const std::vector<int>& vertices, const Adjacency& adjacency, int fade_hops);

}  // namespace ledvae
