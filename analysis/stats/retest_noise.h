// A change between two scans of one subject against the noise of scanning and registering twice,
// measured on a test-retest cohort: rows of D (n x p) are the code differences (second - first) of n
// subjects scanned twice with no real change. Noise covariance S = D'D / n (a known zero mean: the
// sessions' order carries no effect). For a new no-change difference d ~ N(0, Sigma), independent of D,
// T^2 = d' S^-1 d and T^2 (n - p + 1) / (p n) ~ F(p, n - p + 1) exactly (Hotelling's T^2 with n df).
#pragma once
#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace ledvae {

class RetestNoise {
 public:
  // InputError if n < p + 1 or S is singular (a latent that never changes between sessions).
  explicit RetestNoise(const Eigen::MatrixXd& differences);
  long size() const { return n_; }
  const Eigen::VectorXd& sd() const { return sd_; }  // per latent, the no-change difference's sd

  struct Change {
    double t2 = 0, f = 0, p_value = 1;  // p for "no change beyond the noise", exact (upper tail of F)
    double percentile = 0;              // of T^2 among no-change differences, 100 (1 - p)
    Eigen::VectorXd z;                  // per latent d / sd: Student's t with n df under no change
    Eigen::VectorXd half_width_95;      // per latent, a no-change difference lies within +-this with 95 %
  };
  Change change(const Eigen::VectorXd& difference) const;

 private:
  long n_;
  Eigen::VectorXd sd_;
  Eigen::LLT<Eigen::MatrixXd> covariance_;
};

}  // namespace ledvae
