// A change between two scans of one subject against the noise of scanning and registering twice,
// measured on a test-retest cohort: rows of D (n x p) are the code differences (second - first) of n
// subjects scanned twice with no real change (a known zero mean: the sessions' order carries no effect).
// Two tests of a new difference d, combined by taking the larger p-value:
//  - Gaussian: S = D'D / n, T^2 = d' S^-1 d, T^2 (n - p + 1) / (p n) ~ F(p, n - p + 1) exactly when the
//    noise is normal (Hotelling's T^2 with n df).
//  - heavy-tailed: registration noise is not normal (a scan that slides a small region by millimetres
//    now and then), and the Gaussian test then rejects far more often than its level in the tail Holm
//    uses. The noise is fitted as a centred multivariate t (analysis/stats/multivariate_t.h; nu by
//    profile likelihood; its Sigma weighs down the cohort's outlying differences), d scored by
//    q = d' Sigma^-1 d, and q calibrated by a parametric bootstrap: B cohorts of n and one d drawn from
//    t_nu(0, I) (the fit is affine equivariant, so Sigma does not matter), each refitted, nu included;
//    p = (1 + #{q_b >= q}) / (B + 1). (Scoring by the plug-in tail under each draw's own nu instead loses
//    the power at small n: a draw whose nu comes out infinite scores an outlier by the normal tail.)
//    Each draw has its own random stream: the same seed gives the same p on any number of threads.
// Either is valid at its level when its model holds, so the larger is valid under both.
#pragma once
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace ledvae {

struct RetestNoiseOptions {
  int bootstrap = 2000;      // draws calibrating the heavy-tailed test (Holm over 12 regions needs p near 0.004); 0: Gaussian only
  std::uint64_t seed = 20261224;
  int threads = 1;
};

class RetestNoise {
 public:
  // InputError if n < p + 1 or S is singular (a latent that never changes between sessions).
  explicit RetestNoise(const Eigen::MatrixXd& differences, const RetestNoiseOptions& options = {});
  long size() const { return n_; }
  const Eigen::VectorXd& sd() const { return sd_; }  // per latent, the no-change difference's sd
  double tail_nu() const { return nu_; }             // the fitted t's degrees of freedom (infinity: Gaussian)

  struct Change {
    double t2 = 0, f = 0;               // Hotelling's T^2 against S, and its F statistic
    double p_gaussian = 1;              // exact upper tail of F(p, n - p + 1)
    double p_heavy_tailed = 1;          // the bootstrap-calibrated t test; NaN without bootstrap draws
    double p_value = 1;                 // max of the two: "no change beyond the noise"
    double percentile = 0;              // 100 (1 - p_value)
    Eigen::VectorXd z;                  // per latent d / sd: Student's t with n df under normal noise
    Eigen::VectorXd half_width_95;      // per latent, a no-change difference lies within +-this with 95 % (the wider of the normal and the t fit's)
  };
  Change change(const Eigen::VectorXd& difference) const;

 private:
  long n_;
  Eigen::VectorXd sd_;
  Eigen::LLT<Eigen::MatrixXd> covariance_;
  double nu_;
  Eigen::MatrixXd tail_scale_;
  Eigen::LLT<Eigen::MatrixXd> tail_scale_llt_;
  std::vector<double> null_scores_;  // sorted bootstrap q of no-change differences
};

}  // namespace ledvae
