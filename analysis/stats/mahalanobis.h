// A subject's code against a reference cohort (rows = subjects, columns = the p latents of a region):
// d^2 = (x - m)' S^-1 (x - m) with the reference mean m and covariance S (divisor n - 1); percentile
// P(chi^2_p <= d^2), and the exact one for a new draw, d^2 n (n - p) / (p (n^2 - 1)) ~ F(p, n - p).
#pragma once
#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace ledvae {

class ReferenceCohort {
 public:
  explicit ReferenceCohort(const Eigen::MatrixXd& codes);  // InputError if n <= p or S is singular
  long size() const { return n_; }
  const Eigen::VectorXd& mean() const { return mean_; }
  const Eigen::VectorXd& sd() const { return sd_; }

  struct Deviation {
    double d2 = 0, distance = 0, chi2_percentile = 0, f_percentile = 0;
    Eigen::VectorXd z;  // per latent (x - m) / sd
  };
  Deviation deviation(const Eigen::VectorXd& x) const;

 private:
  long n_;
  Eigen::VectorXd mean_, sd_;
  Eigen::LLT<Eigen::MatrixXd> covariance_;
};

}  // namespace ledvae
