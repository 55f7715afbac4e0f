// Canonical correlations between the columns of X (n x p) and Y (n x q), descending, min(p, q) of
// them: the singular values of Qx^T Qy, Qx and Qy orthonormal bases of the centred columns (Hotelling
// 1936; as R's cancor). InputError for fewer rows than columns + 1 or a constant column.
#pragma once
#include <Eigen/Core>

namespace ledvae {

Eigen::VectorXd canonical_correlations(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y);
double pearson_correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

}  // namespace ledvae
