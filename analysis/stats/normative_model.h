// A normative model of one block of codes (a region's latents, or all of them) over age and other
// covariates (issue 32): y = B' x + sqrt(g(age)) e, e ~ N(0, Sigma), x = a natural cubic spline of age
// (analysis/stats/natural_spline.h; degrees of freedom by cross-validation) and the covariates
// (linear; a categorical one as 0/1 indicators, encoded by the caller), g(age) = exp(s(age)) the
// spread's change with age, s a natural spline fitted to the log of the residuals' Mahalanobis norms
// (geometric mean 1 over the reference; spread_df = 0: constant). The mean is refitted by weighted least
// squares (weights 1/g), three rounds. For a new subject at x0 with nu = n - p error df:
// d = (y0 - B'x0) / sqrt(g(age0)), h0 = x0' (X'WX)^-1 x0 / g(age0) (the weighted leverage), T^2 = d'S^-1 d / (1 + h0)
// and (nu - k + 1) T^2 / (k nu) ~ F(k, nu - k + 1): exact for a new draw when g is known (the predictive
// distribution of the multivariate regression), with g estimated an approximation that the calibration
// tests measure. Per latent: t = d_j / sqrt(S_jj (1 + h0)) ~ t(nu).
#pragma once
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "analysis/stats/natural_spline.h"

namespace ledvae {

struct NormativeFitOptions {
  int max_age_df = 6;  // the mean's spline in age: 1 (linear) .. max, the best 5-fold cross-validated log-likelihood
  int spread_df = 2;   // the spread's spline in age; 0: the same spread at every age
  int folds = 5;
};

struct NormativeDeviation {
  double t2 = 0;             // Hotelling's T^2 of the new subject against its predictive distribution
  double f_percentile = 0;   // 100 P(F <= f): the subject's exact predictive percentile
  double p_value = 1;        // upper tail, computed there (not 1 - percentile)
  Eigen::VectorXd expected;  // B' x0: the normative code at the subject's age and covariates
  Eigen::VectorXd t;         // per latent, ~ t(nu)
  Eigen::VectorXd t_p_value; // two-sided
};

// Everything a fitted model is: what `study normative` saves and loads.
struct NormativeParameters {
  std::vector<double> mean_knots;    // the mean's spline in age (its ends: the reference's age range)
  std::vector<double> spread_knots;  // the spread's spline; empty: constant spread
  Eigen::VectorXd spread_coefficients;
  double spread_offset = 0;
  int covariates = 0;
  Eigen::MatrixXd coefficients;           // p x k, p = mean_knots.size() + covariates
  Eigen::MatrixXd weighted_gram_inverse;  // (X'WX)^-1, p x p
  Eigen::MatrixXd residual_covariance;    // S of the standardised residuals, divisor error_df, k x k
  double error_df = 0;                    // n - p
  std::vector<double> cv_log_likelihood;  // per age df 1..max (-inf where the data cannot carry it)
};

class NormativeModel {
 public:
  // age: n values; covariates: n x q (q may be 0); codes: n x k. InputError when the reference cannot
  // carry the model (too few subjects for the design and k, a singular covariance, too few distinct ages).
  static NormativeModel fit(const Eigen::VectorXd& age, const Eigen::MatrixXd& covariates, const Eigen::MatrixXd& codes,
                            const NormativeFitOptions& options = {});
  // A saved model; InputError when its shapes disagree or S is not positive definite.
  explicit NormativeModel(NormativeParameters parameters);

  const NormativeParameters& parameters() const { return p_; }
  int latents() const { return static_cast<int>(p_.residual_covariance.rows()); }
  int age_df() const { return mean_spline_.size() - 1; }
  int spread_df() const { return spread_spline_ ? spread_spline_->size() - 1 : 0; }
  double error_df() const { return p_.error_df; }
  double age_min() const { return p_.mean_knots.front(); }
  double age_max() const { return p_.mean_knots.back(); }

  // The normative mean at (age, covariates) and each latent's predictive standard deviation there
  // (sqrt(S_jj g(age) (1 + h0))); the band of a growth chart is mean +- t quantile x sd.
  struct Band {
    Eigen::VectorXd mean, sd;
  };
  Band band(double age, const Eigen::RowVectorXd& covariates) const;
  // InputError when age lies outside the reference's range (no extrapolation).
  NormativeDeviation deviation(double age, const Eigen::RowVectorXd& covariates, const Eigen::VectorXd& code) const;
  double spread(double age) const;  // g(age)

 private:
  Eigen::RowVectorXd design_row(double age, const Eigen::RowVectorXd& covariates) const;
  double leverage(const Eigen::RowVectorXd& x) const;

  NormativeParameters p_;
  NaturalSpline mean_spline_;
  std::optional<NaturalSpline> spread_spline_;
  Eigen::LLT<Eigen::MatrixXd> residual_llt_;
};

}  // namespace ledvae
