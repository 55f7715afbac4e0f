// Graph Laplacians as Eigen sparse matrices (unit weights). Kirchhoff K = D - A on a region's induced
// subgraph, local index i = vertices[i]; random-walk Tutte T = I - D^-1 A on the whole mesh.
#pragma once
#include <Eigen/SparseCore>
#include <vector>

#include "analysis/geometry/graph.h"

namespace ledvae {

using SparseMatrix = Eigen::SparseMatrix<double>;

// Symmetric positive semi-definite, size vertices.size(); isolated vertices give zero rows/columns.
SparseMatrix kirchhoff_laplacian(const std::vector<int>& vertices, const Adjacency& adjacency);
// Row-normalised, not symmetric: T_ii = 1, T_ij = -1/deg(i); a vertex without neighbours keeps T_ii = 1.
SparseMatrix tutte_laplacian(const Adjacency& adjacency);

}  // namespace ledvae
