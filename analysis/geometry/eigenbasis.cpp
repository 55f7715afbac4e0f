#include "analysis/geometry/eigenbasis.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <Spectra/SymEigsShiftSolver.h>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ledvae {
namespace {

// y = (L - sigma I)^-1 x through a sparse LDL^T; L - sigma I is positive definite for sigma < 0.
class ShiftInvertOperator {
 public:
  using Scalar = double;
  explicit ShiftInvertOperator(const SparseMatrix& laplacian) : laplacian_(laplacian) {}
  Eigen::Index rows() const { return laplacian_.rows(); }
  Eigen::Index cols() const { return laplacian_.cols(); }
  void set_shift(const double& sigma) {
    SparseMatrix identity(laplacian_.rows(), laplacian_.cols());
    identity.setIdentity();
    const SparseMatrix shifted = laplacian_ - sigma * identity;
    solver_.compute(shifted);
    if (solver_.info() != Eigen::Success) throw std::runtime_error("eigensolver: LDL^T factorisation failed");
  }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<const Eigen::VectorXd> x(x_in, laplacian_.rows());
    Eigen::Map<Eigen::VectorXd> y(y_out, laplacian_.rows());
    y.noalias() = solver_.solve(x);
  }

 private:
  const SparseMatrix& laplacian_;
  Eigen::SimplicialLDLT<SparseMatrix> solver_;
};

std::vector<int> components_of(const SparseMatrix& L, int* count) {
  const int n = static_cast<int>(L.rows());
  std::vector<int> label(static_cast<size_t>(n), -1);
  // Column-major and symmetric: the non-zeros of column j are the neighbours of j.
  std::vector<int> stack;
  int c = 0;
  for (int seed = 0; seed < n; ++seed) {
    if (label[seed] >= 0) continue;
    label[seed] = c;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const int j = stack.back();
      stack.pop_back();
      for (SparseMatrix::InnerIterator it(L, j); it; ++it) {
        const int i = static_cast<int>(it.row());
        if (i != j && it.value() != 0.0 && label[i] < 0) {
          label[i] = c;
          stack.push_back(i);
        }
      }
    }
    ++c;
  }
  *count = c;
  return label;
}

// Non-null eigenpairs, ascending, from the sparse shift-invert Lanczos solver.
void sparse_candidates(const SparseMatrix& L, int nev, const EigenSolverOptions& options, Eigen::VectorXd* values,
                       Eigen::MatrixXd* vectors) {
  const int n = static_cast<int>(L.rows());
  const int ncv = std::min(n, std::max(2 * nev + 1, 20));
  ShiftInvertOperator op(L);
  Spectra::SymEigsShiftSolver<ShiftInvertOperator> solver(op, nev, ncv, options.shift);
  solver.init();
  solver.compute(Spectra::SortRule::LargestMagn, 100000, options.tolerance, Spectra::SortRule::SmallestAlge);
  if (solver.info() != Spectra::CompInfo::Successful)
    throw std::runtime_error("eigensolver: Lanczos did not converge for a region of " + std::to_string(n) +
                             " vertices (k = " + std::to_string(nev) + ")");
  *vectors = solver.eigenvectors();
  *values = solver.eigenvalues();
}

}  // namespace

int clamp_eigen_count(int k, int n, bool* clamped) {
  const int limit = std::max(1, n - 1);
  const int out = std::max(1, std::min(k, limit));
  if (clamped) *clamped = out != k;
  return out;
}

void canonicalise_eigenspace(Eigen::Ref<Eigen::MatrixXd> Q) {
  const Eigen::Index n = Q.rows(), d = Q.cols();
  Eigen::VectorXd remaining = Q.rowwise().squaredNorm();
  Eigen::MatrixXd V(n, d);
  for (Eigen::Index j = 0; j < d; ++j) {
    const double largest = remaining.maxCoeff();
    Eigen::Index pivot = 0;
    while (remaining[pivot] < largest * (1.0 - 1e-9)) ++pivot;
    Eigen::VectorXd column = Q * Q.row(pivot).transpose();
    for (Eigen::Index l = 0; l < j; ++l) column -= V.col(l) * V(pivot, l);
    V.col(j) = column / column.norm();
    remaining -= V.col(j).cwiseAbs2();
  }
  Q = V;
}

Eigenbasis laplacian_eigenbasis(const SparseMatrix& L, int k, const EigenSolverOptions& options) {
  const int n = static_cast<int>(L.rows());
  if (k < 1 || k > std::max(1, n - 1))
    throw std::invalid_argument("laplacian_eigenbasis: k = " + std::to_string(k) + " is not in [1, n-1] for n = " +
                                std::to_string(n));
  int c = 0;
  const std::vector<int> component = components_of(L, &c);
  Eigenbasis out;
  out.null_dimension = std::min(c, k);
  out.eigenvalues = Eigen::VectorXd::Zero(k);
  out.vectors = Eigen::MatrixXd::Zero(n, k);
  std::vector<int> sizes(static_cast<size_t>(c), 0);
  for (int i = 0; i < n; ++i) ++sizes[component[i]];
  for (int i = 0; i < n; ++i)
    if (component[i] < k) out.vectors(i, component[i]) = 1.0 / std::sqrt(static_cast<double>(sizes[component[i]]));
  const int needed = k - out.null_dimension;
  if (needed == 0) return out;

  const bool dense = options.path == EigenSolverPath::Dense ||
                     (options.path == EigenSolverPath::Automatic && n <= options.dense_max_size);
  int extra = 8;
  for (;;) {
    Eigen::VectorXd values;
    Eigen::MatrixXd vectors;
    if (dense) {
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver{Eigen::MatrixXd(L)};
      if (solver.info() != Eigen::Success) throw std::runtime_error("eigensolver: dense solver failed");
      values = solver.eigenvalues();
      vectors = solver.eigenvectors();
    } else {
      sparse_candidates(L, std::min(k + extra, n - 1), options, &values, &vectors);
    }
    // The first c eigenpairs are the null space, replaced by the indicators above.
    const int available = static_cast<int>(values.size()) - c;
    if (available < needed) throw std::runtime_error("eigensolver: fewer eigenpairs than requested");
    const double scale = std::max(1.0, std::abs(values[values.size() - 1]));
    if (c < values.size() && std::abs(values[c]) < 1e-9 * scale)
      throw std::runtime_error("eigensolver: more zero eigenvalues than connected components");
    Eigen::VectorXd candidate_values = values.segment(c, available);
    Eigen::MatrixXd candidates = vectors.middleCols(c, available);
    for (int j = 0; j < available; ++j)
      candidate_values[j] = candidates.col(j).dot(L * candidates.col(j));  // Rayleigh quotient
    // Group into eigenspaces and check that the one holding the last wanted pair is complete.
    int end_of_last = needed;
    while (end_of_last < available &&
           candidate_values[end_of_last] - candidate_values[end_of_last - 1] <=
               options.degeneracy_tolerance * std::max(1.0, std::abs(candidate_values[end_of_last - 1])))
      ++end_of_last;
    const bool complete = dense || end_of_last < available || k + extra >= n - 1;
    if (!complete) {
      extra *= 2;
      continue;
    }
    int start = 0;
    while (start < needed) {
      int stop = start + 1;
      while (stop < available && candidate_values[stop] - candidate_values[stop - 1] <=
                                     options.degeneracy_tolerance * std::max(1.0, std::abs(candidate_values[stop - 1])))
        ++stop;
      canonicalise_eigenspace(candidates.middleCols(start, stop - start));
      start = stop;
    }
    out.eigenvalues.tail(needed) = candidate_values.head(needed);
    out.vectors.rightCols(needed) = candidates.leftCols(needed);
    return out;
  }
}

}  // namespace ledvae
