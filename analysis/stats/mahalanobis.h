// A subject's code against a reference cohort (rows = subjects, columns = the p latents of a region):
// d^2 = (x - m)' S^-1 (x - m) with the reference mean m and covariance S (divisor n - 1). For a new
// draw from the reference's (Gaussian) distribution d^2 n (n - p) / (p (n^2 - 1)) ~ F(p, n - p)
// exactly: that gives the percentile and p-value the studies use. P(chi^2_p <= d^2), the large-n
// limit, is kept for comparison; it is anti-conservative for tens to hundreds of reference subjects.
#pragma once
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

namespace ledvae {

class ReferenceCohort {
 public:
  explicit ReferenceCohort(const Eigen::MatrixXd& codes);  // InputError if n <= p or S is singular
  long size() const { return n_; }
  const Eigen::VectorXd& mean() const { return mean_; }
  const Eigen::VectorXd& sd() const { return sd_; }

  struct Deviation {
    double d2 = 0, distance = 0, chi2_percentile = 0, f_percentile = 0;
    double p_value = 1;  // exact, for a new draw: 1 - f_percentile / 100, computed in the upper tail
    Eigen::VectorXd z;  // per latent (x - m) / sd
  };
  Deviation deviation(const Eigen::VectorXd& x) const;

 private:
  long n_;
  Eigen::VectorXd mean_, sd_;
  Eigen::LLT<Eigen::MatrixXd> covariance_;
};

// One subject over several regions: each region's exact p-value, Holm-adjusted across the regions, so
// that a subject drawn from the reference distribution has at most an `alpha` chance of any region
// being flagged (familywise error).
struct RegionFlags {
  Eigen::VectorXd holm_p;
  std::vector<bool> deviates;  // holm_p < alpha
  bool any = false;
};
RegionFlags flag_deviating_regions(const Eigen::VectorXd& p_values, double alpha = 0.05);

}  // namespace ledvae
