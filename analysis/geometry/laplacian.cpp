#include "analysis/geometry/laplacian.h"

#include <unordered_map>

namespace ledvae {

SparseMatrix kirchhoff_laplacian(const std::vector<int>& vertices, const Adjacency& adjacency) {
  std::unordered_map<int, int> local;
  local.reserve(vertices.size() * 2);
  for (size_t i = 0; i < vertices.size(); ++i) local.emplace(vertices[i], static_cast<int>(i));
  std::vector<Eigen::Triplet<double>> entries;
  for (size_t i = 0; i < vertices.size(); ++i) {
    int degree = 0;
    for (const int* n = adjacency.begin(vertices[i]); n != adjacency.end(vertices[i]); ++n) {
      auto it = local.find(*n);
      if (it == local.end()) continue;
      entries.emplace_back(static_cast<int>(i), it->second, -1.0);
      ++degree;
    }
    if (degree > 0) entries.emplace_back(static_cast<int>(i), static_cast<int>(i), static_cast<double>(degree));
  }
  const auto n = static_cast<Eigen::Index>(vertices.size());
  SparseMatrix K(n, n);
  K.setFromTriplets(entries.begin(), entries.end());
  return K;
}

SparseMatrix tutte_laplacian(const Adjacency& adjacency) {
  const int n = adjacency.vertex_count();
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(adjacency.neighbours.size() + static_cast<size_t>(n));
  for (int v = 0; v < n; ++v) {
    entries.emplace_back(v, v, 1.0);
    const int degree = adjacency.degree(v);
    for (const int* u = adjacency.begin(v); u != adjacency.end(v); ++u) entries.emplace_back(v, *u, -1.0 / degree);
  }
  SparseMatrix T(n, n);
  T.setFromTriplets(entries.begin(), entries.end());
  return T;
}

}  // namespace ledvae
