#include "analysis/geometry/eigenbasis.h"

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <cmath>
#include <cstring>
#include <numeric>

#include "analysis/geometry/laplacian.h"
#include "analysis/synthetic/phantom.h"
#include "analysis/core/random.h"
#include "analysis/shape/template.h"
#include "test_support.h"

namespace ledvae {
namespace {

Adjacency path_graph(int n, bool cycle) {
  Edges e(n - 1 + (cycle ? 1 : 0), 2);
  for (int i = 0; i + 1 < n; ++i) e.row(i) << i, i + 1;
  if (cycle) e.row(n - 1) << 0, n - 1;
  return adjacency_from_edges(e, n);
}

std::vector<int> all_vertices(int n) {
  std::vector<int> v(static_cast<size_t>(n));
  std::iota(v.begin(), v.end(), 0);
  return v;
}

void expect_orthonormal(const Eigen::MatrixXd& U, double tolerance) {
  const Eigen::MatrixXd gram = U.transpose() * U;
  EXPECT_LT((gram - Eigen::MatrixXd::Identity(U.cols(), U.cols())).cwiseAbs().maxCoeff(), tolerance);
}

void expect_eigenpairs(const SparseMatrix& L, const Eigenbasis& b, double tolerance) {
  for (Eigen::Index j = 0; j < b.vectors.cols(); ++j)
    EXPECT_LT((L * b.vectors.col(j) - b.eigenvalues[j] * b.vectors.col(j)).norm(), tolerance) << "column " << j;
}

TEST(Laplacian, KirchhoffOfAPathAndTutteRows) {
  const Adjacency a = path_graph(4, false);
  const Eigen::MatrixXd K(kirchhoff_laplacian(all_vertices(4), a));
  Eigen::MatrixXd expected(4, 4);
  expected << 1, -1, 0, 0, -1, 2, -1, 0, 0, -1, 2, -1, 0, 0, -1, 1;
  EXPECT_EQ(K, expected);
  // Subgraph {0, 1, 3}: the edge 2-3 leaves the region, so vertex 3 is isolated.
  const Eigen::MatrixXd S(kirchhoff_laplacian({0, 1, 3}, a));
  Eigen::MatrixXd sub(3, 3);
  sub << 1, -1, 0, -1, 1, 0, 0, 0, 0;
  EXPECT_EQ(S, sub);
  const Eigen::MatrixXd T(tutte_laplacian(a));
  Eigen::MatrixXd tutte(4, 4);
  tutte << 1, -1, 0, 0, -0.5, 1, -0.5, 0, 0, -0.5, 1, -0.5, 0, 0, -1, 1;
  EXPECT_EQ(T, tutte);
}

TEST(Eigenbasis, PathGraphSpectrumIsAnalytic) {
  for (EigenSolverPath path : {EigenSolverPath::Dense, EigenSolverPath::Sparse}) {
    const int n = 700, k = 30;
    const SparseMatrix L = kirchhoff_laplacian(all_vertices(n), path_graph(n, false));
    EigenSolverOptions o;
    o.path = path;
    const Eigenbasis b = laplacian_eigenbasis(L, k, o);
    for (int j = 0; j < k; ++j) EXPECT_NEAR(b.eigenvalues[j], 2 - 2 * std::cos(M_PI * j / n), 1e-10) << j;
    EXPECT_EQ(b.null_dimension, 1);
    expect_orthonormal(b.vectors, 1e-10);
    expect_eigenpairs(L, b, 1e-8);
    // Sign rule: the largest-magnitude entry of each non-null vector is positive; on (numerical)
    // ties, the first one. Path eigenvectors are symmetric, so their extreme entries do tie.
    for (int j = 1; j < k; ++j) {
      const double largest = b.vectors.col(j).cwiseAbs().maxCoeff();
      Eigen::Index at = 0;
      while (std::abs(b.vectors(at, j)) < largest * (1 - 1e-6)) ++at;
      EXPECT_GT(b.vectors(at, j), 0) << "column " << j;
    }
  }
}

TEST(Eigenbasis, CycleGraphDegeneratePairsGetTheCanonicalBasis) {
  const int n = 900, k = 21;
  const SparseMatrix L = kirchhoff_laplacian(all_vertices(n), path_graph(n, true));
  EigenSolverOptions dense, sparse;
  dense.path = EigenSolverPath::Dense;
  sparse.path = EigenSolverPath::Sparse;
  const Eigenbasis a = laplacian_eigenbasis(L, k, dense), b = laplacian_eigenbasis(L, k, sparse);
  for (int j = 0; j < k; ++j) {
    const double expected = 2 - 2 * std::cos(2 * M_PI * ((j + 1) / 2) / n);
    EXPECT_NEAR(a.eigenvalues[j], expected, 1e-10) << j;
    EXPECT_NEAR(b.eigenvalues[j], expected, 1e-10) << j;
  }
  expect_orthonormal(b.vectors, 1e-10);
  expect_eigenpairs(L, b, 1e-8);
  // Both solvers return different bases of each 2-D eigenspace; after canonicalisation they agree.
  EXPECT_LT((a.vectors - b.vectors).cwiseAbs().maxCoeff(), 1e-7);
}

TEST(Eigenbasis, CanonicalBasisDoesNotDependOnTheInputBasis) {
  Rng rng(7);
  Eigen::MatrixXd A(50, 4);
  for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = rng.normal();
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(A).householderQ() * Eigen::MatrixXd::Identity(50, 4);
  Eigen::MatrixXd R(4, 4);
  for (Eigen::Index i = 0; i < R.size(); ++i) R.data()[i] = rng.normal();
  const Eigen::MatrixXd rotation = Eigen::HouseholderQR<Eigen::MatrixXd>(R).householderQ();
  Eigen::MatrixXd first = Q, second = Q * rotation;
  canonicalise_eigenspace(first);
  canonicalise_eigenspace(second);
  EXPECT_LT((first - second).cwiseAbs().maxCoeff(), 1e-12);
  expect_orthonormal(first, 1e-12);
  EXPECT_LT((first * first.transpose() - Q * Q.transpose()).cwiseAbs().maxCoeff(), 1e-12);  // same span
}

TEST(Eigenbasis, TwoComponentsGiveTwoIndicatorNullVectors) {
  // Two paths (0..9 and 10..24) plus an isolated vertex 25 in one "region".
  Edges e(9 + 14, 2);
  int r = 0;
  for (int i = 0; i < 9; ++i) e.row(r++) << i, i + 1;
  for (int i = 10; i < 24; ++i) e.row(r++) << i, i + 1;
  const Adjacency a = adjacency_from_edges(e, 26);
  const SparseMatrix L = kirchhoff_laplacian(all_vertices(26), a);
  const Eigenbasis b = laplacian_eigenbasis(L, 8);
  EXPECT_EQ(b.null_dimension, 3);
  for (int j = 0; j < 3; ++j) EXPECT_EQ(b.eigenvalues[j], 0.0);
  EXPECT_GT(b.eigenvalues[3], 1e-3);
  for (int i = 0; i < 26; ++i) {
    EXPECT_EQ(b.vectors(i, 0), i < 10 ? 1 / std::sqrt(10.0) : 0.0);
    EXPECT_EQ(b.vectors(i, 1), i >= 10 && i < 25 ? 1 / std::sqrt(15.0) : 0.0);
    EXPECT_EQ(b.vectors(i, 2), i == 25 ? 1.0 : 0.0);
  }
  expect_orthonormal(b.vectors, 1e-10);
  expect_eigenpairs(L, b, 1e-8);
}

TEST(Eigenbasis, SparseAndDenseAgreeOnAMidSizeRegionAndRunsAreBitIdentical) {
  const Phantom phantom = make_phantom(5000);
  TemplateOptions o;
  const Template t = make_template(phantom.mesh, o, "phantom");
  // The largest phantom region (about 1,300 vertices).
  const Region* largest = &t.regions()[0];
  for (const auto& r : t.regions())
    if (r.feature.size() > largest->feature.size()) largest = &r;
  ASSERT_GT(largest->feature.size(), 1000u);
  const SparseMatrix L = kirchhoff_laplacian(largest->feature, t.adjacency);
  EigenSolverOptions dense, sparse;
  dense.path = EigenSolverPath::Dense;
  sparse.path = EigenSolverPath::Sparse;
  const Eigenbasis a = laplacian_eigenbasis(L, 50, dense), b = laplacian_eigenbasis(L, 50, sparse);
  EXPECT_LT((a.eigenvalues - b.eigenvalues).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((a.vectors - b.vectors).cwiseAbs().maxCoeff(), 1e-6);
  expect_orthonormal(b.vectors, 1e-10);
  const Eigenbasis again = laplacian_eigenbasis(L, 50, sparse);
  EXPECT_EQ(0, std::memcmp(again.vectors.data(), b.vectors.data(), sizeof(double) * b.vectors.size()));
  EXPECT_EQ(0, std::memcmp(again.eigenvalues.data(), b.eigenvalues.data(), sizeof(double) * 50));
}

TEST(Eigenbasis, ClampsKToRegionSize) {
  bool clamped = false;
  EXPECT_EQ(clamp_eigen_count(45, 10, &clamped), 9);
  EXPECT_TRUE(clamped);
  EXPECT_EQ(clamp_eigen_count(45, 46, &clamped), 45);
  EXPECT_FALSE(clamped);
  const SparseMatrix L = kirchhoff_laplacian(all_vertices(10), path_graph(10, false));
  const Eigenbasis b = laplacian_eigenbasis(L, 9);
  EXPECT_NEAR(b.eigenvalues[8], 2 - 2 * std::cos(M_PI * 8 / 10), 1e-12);
  EXPECT_THROW(laplacian_eigenbasis(L, 10), std::invalid_argument);
}

}  // namespace
}  // namespace ledvae
