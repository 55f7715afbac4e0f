// The mesh hierarchy for pooling: level by level, greedy quadric-error edge collapse onto an existing
// endpoint (vertices never move) with the link condition enforced, so every coarse mesh stays a
// 2-manifold. levels[l].kept lists, for each vertex of level l+1, its index in level l (D is a pure
// selection); levels[l].up is the (N_l x N_{l+1}) matrix of barycentric coordinates of each level-l
// vertex projected onto its closest level-(l+1) triangle: three entries per row, rows summing to 1,
// kept vertices mapping to themselves with a single 1.
#pragma once
#include <Eigen/SparseCore>
#include <vector>

#include "analysis/geometry/mesh.h"

namespace ledvae {

struct HierarchyLevel {
  Mesh mesh;                            // level l + 1 (positions are a subset of level l's)
  std::vector<int> kept;                // size N_{l+1}: index in level l of each vertex
  Eigen::SparseMatrix<double> up;       // N_l x N_{l+1}
  int target_vertices = 0;              // ceil(N_l / factor); the link condition may leave a few more
};

struct Hierarchy {
  std::vector<Mesh> meshes;             // meshes[0] = the template, meshes[l] = level l
  std::vector<HierarchyLevel> levels;   // levels[l] maps meshes[l] -> meshes[l + 1]
};

// One simplification step: collapse until ceil(N / factor) vertices remain (or no edge may collapse).
HierarchyLevel simplify_level(const Mesh& mesh, int factor);
Hierarchy build_hierarchy(const Mesh& template_mesh, const std::vector<int>& factors);

// Every edge in one or two faces and every vertex's faces forming a single fan.
bool is_manifold(const Mesh& mesh);

}  // namespace ledvae
