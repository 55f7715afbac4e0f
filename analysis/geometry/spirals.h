// SpiralNet++ spirals (Gong et al. 2019): for each vertex, L indices — the vertex, then its one-ring in
// circular order, then the following rings — taking every d-th of the first L*d. Ring order: around
// each vertex, neighbours follow the face winding (counter-clockwise seen from outside); an interior
// vertex's ring starts at its smallest-index neighbour, a boundary vertex's at the neighbour that
// begins its fan. Where the rings run out, the L*d Euclidean nearest vertices (the vertex first).
#pragma once
#include <Eigen/Core>
#include <vector>

#include "analysis/geometry/mesh.h"

namespace ledvae {

using Spirals = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;  // N x L

// The ordered one-ring of every vertex; InputError for a non-manifold vertex (two separate fans).
std::vector<std::vector<int>> ordered_one_rings(const Mesh& mesh);
Spirals compute_spirals(const Mesh& mesh, int length = 9, int dilation = 1);

}  // namespace ledvae
