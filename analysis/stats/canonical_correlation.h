// Canonical correlations between the columns of X (n x p) and Y (n x q), descending, min(p, q) of
// them: the singular values of Qx^T Qy, Qx and Qy orthonormal bases of the centred columns (Hotelling
// 1936; as R's cancor). InputError for fewer rows than columns + 1 or a constant column.
#pragma once
#include <Eigen/Core>
#include <vector>

namespace ledvae {

Eigen::VectorXd canonical_correlations(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y);
double pearson_correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

// The sequential tests that canonical dimensions k.. are all zero: Wilks' Lambda_k = prod_{i>=k} (1 - r_i^2)
// and Rao's F on df1 = p_k q_k, df2 = (n - 3/2 - (p + q)/2) t - p_k q_k / 2 + 1 with p_k = p - k + 1,
// q_k = q - k + 1 (as R candisc::Wilks); n is reduced by removed_df, the covariate columns regressed
// out of both sides beforehand.
struct CanonicalDimensionTest {
  double correlation = 0, wilks = 1, f = 0, df1 = 0, df2 = 0, p_value = 1;
};
std::vector<CanonicalDimensionTest> canonical_correlation_tests(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y,
                                                                int removed_df = 0);

}  // namespace ledvae
