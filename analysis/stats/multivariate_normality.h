// Multivariate normality of the rows of X (n observations x p variables), with the covariance of
// divisor n (as Mardia 1970, Henze & Zirkler 1990, and R MVN's defaults). InputError when n <= p, a
// column is constant or non-finite, or the covariance is singular.
#pragma once
#include <Eigen/Core>

namespace ledvae {

// Mardia: b1 = sum_jk d_jk^3 / n^2 with d_jk = (x_j - m)' S^-1 (x_k - m); n b1 / 6 ~ chi^2 with
// p(p+1)(p+2)/6 df, times the small-sample factor k = (p+1)(n+1)(n+3) / (n((n+1)(p+1) - 6)) below
// n = 20 (as R MVN). b2 = mean_j d_jj^2; z = (b2 - p(p+2)) sqrt(n / (8 p (p+2))) ~ N(0,1), two-sided.
struct MardiaResult {
  bool small_sample = false;  // n < 20: the skewness statistic carries k
  double skewness = 0, skewness_statistic = 0, skewness_df = 0, skewness_p = 1;
  double kurtosis = 0, kurtosis_z = 0, kurtosis_p = 1;
};
MardiaResult mardia(const Eigen::MatrixXd& X);

// Henze-Zirkler HZ with the smoothing b = ((2p + 1) n / 4)^(1/(p+4)) / sqrt(2) and the log-normal
// approximation of its null distribution (as R MVN::hz).
struct HenzeZirklerResult {
  double statistic = 0, p_value = 1;
};
HenzeZirklerResult henze_zirkler(const Eigen::MatrixXd& X);

}  // namespace ledvae
