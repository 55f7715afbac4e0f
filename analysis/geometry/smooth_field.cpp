#include "analysis/geometry/smooth_field.h"

#include "analysis/core/errors.h"

namespace ledvae {

SmoothFieldSolver::SmoothFieldSolver(Eigen::Index vertices, std::vector<std::pair<int, int>> edges, std::string what)
    : n_(vertices), edges_(std::move(edges)), what_(std::move(what)) {}

Eigen::MatrixXd SmoothFieldSolver::solve(const Eigen::VectorXd& weight, double alpha, const Eigen::MatrixXd& targets) {
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(edges_.size() * 4 + static_cast<size_t>(n_));
  for (Eigen::Index i = 0; i < n_; ++i) t.emplace_back(static_cast<int>(i), static_cast<int>(i), weight[i]);
  for (const auto& [a, b] : edges_) {
    t.emplace_back(a, a, alpha);
    t.emplace_back(b, b, alpha);
    t.emplace_back(a, b, -alpha);
    t.emplace_back(b, a, -alpha);
  }
  Eigen::SparseMatrix<double> system(n_, n_);
  system.setFromTriplets(t.begin(), t.end());
  if (!analysed_) {
    solver_.analyzePattern(system);
    analysed_ = true;
  }
  solver_.factorize(system);
  if (solver_.info() != Eigen::Success) throw InputError(what_ + ": the smoothness system could not be factorised");
  return solver_.solve(weight.asDiagonal() * targets);
}

}  // namespace ledvae
