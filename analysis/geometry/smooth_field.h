// A smooth field on a mesh's vertices pulled towards per-vertex targets: x (N x C) minimising
//   sum_i w_i |x_i - b_i|^2 + alpha sum_edges |x_a - x_b|^2,  i.e.  (diag(w) + alpha L) x = diag(w) b,
// L the graph Laplacian of the edges given (an edge listed twice weighs twice). The sparsity pattern is
// analysed once; each solve factorises anew (the weights change between passes).
#pragma once
#include <Eigen/Core>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <string>
#include <utility>
#include <vector>

namespace ledvae {

class SmoothFieldSolver {
 public:
  // `what` names the caller in the InputError of a system that cannot be factorised.
  SmoothFieldSolver(Eigen::Index vertices, std::vector<std::pair<int, int>> edges, std::string what);
  Eigen::MatrixXd solve(const Eigen::VectorXd& weight, double alpha, const Eigen::MatrixXd& targets);

 private:
  Eigen::Index n_;
  std::vector<std::pair<int, int>> edges_;
  std::string what_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver_;
  bool analysed_ = false;
};

}  // namespace ledvae
