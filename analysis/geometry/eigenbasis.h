// The k smallest eigenpairs of a graph Laplacian (symmetric PSD, unit weights), ascending, made
// deterministic: null space = normalised component indicators (ordered by smallest local index);
// every other eigenspace (a single vector or a degenerate cluster) gets the canonical basis below.
//
// Canonical basis of an eigenspace with orthonormal basis Q (n x d): pivoted Cholesky of the
// projector P = Q Q^T, which does not depend on the Q the solver happened to return. Step j picks
// the pivot row i with the largest remaining diagonal of P (ties within 1e-9 relative: the smallest
// index) and takes v_j = (P - sum_{l<j} v_l v_l^T) e_i, normalised; so v_j[i] > 0. For d = 1 this
// is the sign rule "the largest-magnitude entry is positive (the first such entry on ties)".
#pragma once
#include <Eigen/Core>

#include "analysis/geometry/laplacian.h"

namespace ledvae {

struct Eigenbasis {
  Eigen::VectorXd eigenvalues;  // k, ascending; exactly 0 for the null space
  Eigen::MatrixXd vectors;      // n x k, orthonormal columns
  int null_dimension = 0;       // number of connected components among the k
};

enum class EigenSolverPath { Automatic, Dense, Sparse };

struct EigenSolverOptions {
  EigenSolverPath path = EigenSolverPath::Automatic;
  int dense_max_size = 600;         // Automatic: dense SelfAdjointEigenSolver up to this size
  double shift = -1e-3;             // shift-invert sigma, slightly negative because K is singular
  double tolerance = 1e-12;         // Lanczos convergence tolerance (relative)
  double degeneracy_tolerance = 1e-8;  // eigenvalues closer than this (relative) form one eigenspace
};

// k is clamped by the caller (see clamp_eigen_count); requires 1 <= k <= n - 1 for the sparse path.
Eigenbasis laplacian_eigenbasis(const SparseMatrix& laplacian, int k, const EigenSolverOptions& options = {});

// min(k, n - 1), at least 1; *clamped tells whether it changed.
int clamp_eigen_count(int k, int n, bool* clamped);

// Applies the canonical basis rule above to Q in place (columns replaced, same span).
void canonicalise_eigenspace(Eigen::Ref<Eigen::MatrixXd> Q);

}  // namespace ledvae
