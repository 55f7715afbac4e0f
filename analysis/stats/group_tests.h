// Group comparisons of multivariate codes: rows are subjects, columns the p variables of one region.
// Conventions: differences are group A minus group B (B = the reference); covariances have divisor
// n - 1 (pooled: sum of within-group scatter / (n - groups)). InputError names what is degenerate.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace ledvae {

// Ledoit-Wolf (2004) shrinkage of a scatter estimate S (from the centred rows C, divisor n) towards
// (tr S / p) I: intensity = min(1, sum_k |c_k c_k' - S|_F^2 / n^2 / |S - (tr S / p) I|_F^2).
struct ShrunkCovariance {
  Eigen::MatrixXd covariance;
  double intensity = 0;
};
ShrunkCovariance ledoit_wolf(const Eigen::MatrixXd& centred_rows);

enum class CovarianceMethod { Pooled, Shrinkage };

// Two-sample Hotelling T^2 = n_a n_b / (n_a + n_b) d' S^-1 d with S the pooled covariance; F =
// (n - p - 1) / (p (n - 2)) T^2 on (p, n - p - 1) df, exact under normality. With Shrinkage, S is the
// Ledoit-Wolf shrunk pooled covariance and the F p-value only approximate (use the permutation p).
struct HotellingResult {
  double t2 = 0, f = 0, df1 = 0, df2 = 0, p_value = 1, shrinkage = 0;
};
HotellingResult hotelling_two_sample(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                     CovarianceMethod method = CovarianceMethod::Pooled);

// The multivariate general linear hypothesis for nested designs X_reduced within X_full (both with the
// intercept column): H = E_reduced - E_full, E = E_full, eigenvalues l of E^-1 H, s = min(p, q),
// q = rank(X_full) - rank(X_reduced), error df v = n - rank(X_full). Pillai V = sum l/(1+l) and Wilks
// Lambda = prod 1/(1+l) with their usual F approximations (Pillai: (2N+s+1)/(2m+s+1) V/(s-V) with
// m = (|p-q|-1)/2, N = (v-p-1)/2; Wilks: Rao's F). One-way MANOVA is X_full = [1, group dummies];
// MANCOVA adds the covariates to both designs.
struct LinearHypothesisResult {
  double pillai = 0, pillai_f = 0, pillai_df1 = 0, pillai_df2 = 0, pillai_p = 1;
  double wilks = 1, wilks_f = 0, wilks_df1 = 0, wilks_df2 = 0, wilks_p = 1;
  int hypothesis_df = 0, error_df = 0;
};
LinearHypothesisResult multivariate_linear_hypothesis(const Eigen::MatrixXd& Y, const Eigen::MatrixXd& X_reduced,
                                                      const Eigen::MatrixXd& X_full);

// Label-permutation p-value (b + 1) / (m + 1), b the permutations whose statistic is at least the
// observed one (relative tolerance 1e-12, so ties count; Phipson & Smyth 2010). Permutation i shuffles
// with stream i of the seed, so the result depends on neither thread count nor timing.
struct PermutationOptions {
  long permutations = 9999;
  std::uint64_t seed = 1;
  int threads = 1;
  std::string progress_label;  // empty: no progress
};
struct PermutationResult {
  double observed = 0, p_value = 1;
  long permutations = 0, at_least_as_extreme = 0;
};
// statistic(order) evaluates the test statistic with the rows of the data taken in `order`.
PermutationResult permutation_test(long rows, const std::function<double(const std::vector<int>& order)>& statistic,
                                   const PermutationOptions& options);

// Two groups: permutation of the labels, statistic T^2 (with the same covariance method).
PermutationResult hotelling_permutation(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, CovarianceMethod method,
                                        const PermutationOptions& options);
// Nested designs: Freedman-Lane permutation of the reduced model's residuals, statistic Pillai's V.
// Without covariates (X_reduced = intercept) this is the plain label permutation.
PermutationResult linear_hypothesis_permutation(const Eigen::MatrixXd& Y, const Eigen::MatrixXd& X_reduced,
                                                const Eigen::MatrixXd& X_full, const PermutationOptions& options);

// Welch's unequal-variance t (Welch-Satterthwaite df, two-sided p) and Cohen's d with the pooled sd.
struct WelchResult {
  double mean_difference = 0, t = 0, df = 0, p_value = 1, cohens_d = 0;
};
WelchResult welch_t(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

}  // namespace ledvae
