#include "analysis/stats/normative_model.h"

#include <Eigen/QR>
#include <algorithm>
#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "analysis/core/errors.h"
#include "analysis/stats/f_tests.h"

namespace ledvae {

namespace {

std::string short_text(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

Eigen::MatrixXd design(const NaturalSpline& spline, const Eigen::VectorXd& age, const Eigen::MatrixXd& covariates) {
  Eigen::MatrixXd x(age.size(), spline.size() + covariates.cols());
  x.leftCols(spline.size()) = spline.basis(age);
  if (covariates.cols() > 0) x.rightCols(covariates.cols()) = covariates;  // no block of an empty matrix: its data pointer is null
  return x;
}

// Weighted least squares of every column of y on x: coefficients, (X'WX)^-1, the standardised residuals.
struct WeightedFit {
  Eigen::MatrixXd coefficients, gram_inverse, standardised_residuals;
};

WeightedFit weighted_fit(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y, const Eigen::VectorXd& spread) {
  const Eigen::VectorXd w = spread.cwiseInverse();
  const Eigen::MatrixXd xtw = x.transpose() * w.asDiagonal();
  const Eigen::MatrixXd gram = xtw * x;
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(gram);
  if (qr.rank() < gram.rows())
    throw InputError("the reference's design (age spline and covariates) is rank-deficient: a covariate is constant or collinear");
  WeightedFit f;
  f.gram_inverse = qr.inverse();
  f.coefficients = f.gram_inverse * (xtw * y);
  f.standardised_residuals = (y - x * f.coefficients).array().colwise() / spread.array().sqrt();
  return f;
}

// Held-out Gaussian log-likelihood of a constant-spread fit with `df` in age, over `folds` folds
// (subject i in fold i mod folds).
double cross_validated_log_likelihood(const Eigen::VectorXd& age, const Eigen::MatrixXd& covariates, const Eigen::MatrixXd& y, int df,
                                      int folds) {
  const Eigen::Index n = y.rows(), k = y.cols();
  double total = 0;
  for (int fold = 0; fold < folds; ++fold) {
    std::vector<Eigen::Index> train, test;
    for (Eigen::Index i = 0; i < n; ++i) (i % folds == fold ? test : train).push_back(i);
    const Eigen::VectorXd train_age = age(train);
    const NaturalSpline spline = NaturalSpline::for_data(train_age, df);
    const Eigen::MatrixXd train_covariates = covariates.cols() > 0 ? Eigen::MatrixXd(covariates(train, Eigen::all))
                                                                   : Eigen::MatrixXd(static_cast<Eigen::Index>(train.size()), 0);
    const Eigen::MatrixXd x = design(spline, train_age, train_covariates);
    const double nu = static_cast<double>(x.rows() - x.cols());
    if (nu <= static_cast<double>(k)) return -std::numeric_limits<double>::infinity();
    const WeightedFit f = weighted_fit(x, y(train, Eigen::all), Eigen::VectorXd::Ones(x.rows()));
    const Eigen::MatrixXd s = f.standardised_residuals.transpose() * f.standardised_residuals / nu;
    const Eigen::LLT<Eigen::MatrixXd> llt(s);
    if (llt.info() != Eigen::Success) return -std::numeric_limits<double>::infinity();
    const double log_det = 2 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
    for (const Eigen::Index i : test) {
      const double a = std::clamp(age(i), spline.knots().front(), spline.knots().back());  // natural splines extrapolate linearly; stay inside
      Eigen::RowVectorXd row(x.cols());
      row.head(spline.size()) = spline.basis(a);
      for (Eigen::Index c = 0; c < covariates.cols(); ++c) row(spline.size() + c) = covariates(i, c);
      const Eigen::VectorXd d = y.row(i).transpose() - f.coefficients.transpose() * row.transpose();
      total += -0.5 * (log_det + d.dot(llt.solve(d)));
    }
  }
  return total;
}

}  // namespace

NormativeModel NormativeModel::fit(const Eigen::VectorXd& age, const Eigen::MatrixXd& covariates, const Eigen::MatrixXd& codes,
                                   const NormativeFitOptions& options) {
  const Eigen::Index n = codes.rows(), k = codes.cols();
  if (age.size() != n || covariates.rows() != n) throw InputError("normative model: one age and one covariate row per reference subject");
  if (options.max_age_df < 1 || options.spread_df < 0 || options.folds < 2) throw InputError("normative model: impossible options");
  if (!age.allFinite() || !codes.allFinite() || !covariates.allFinite()) throw InputError("normative model: non-finite age, covariate or code");
  NormativeParameters p;
  // The mean's degrees of freedom: the best cross-validated fit among those the data can carry.
  int best_df = 1;
  for (int df = 1; df <= options.max_age_df; ++df) {
    double score = -std::numeric_limits<double>::infinity();
    try {
      score = cross_validated_log_likelihood(age, covariates, codes, df, options.folds);
    } catch (const InputError&) {
      if (df == 1) throw;
    }
    p.cv_log_likelihood.push_back(score);
    if (score > p.cv_log_likelihood[static_cast<size_t>(best_df - 1)]) best_df = df;
  }
  const NaturalSpline mean_spline = NaturalSpline::for_data(age, best_df);
  p.mean_knots = mean_spline.knots();
  p.covariates = static_cast<int>(covariates.cols());
  const Eigen::MatrixXd x = design(mean_spline, age, covariates);
  p.error_df = static_cast<double>(n - x.cols());
  if (p.error_df - static_cast<double>(k) + 1 < 1)
    throw InputError("normative model: " + std::to_string(n) + " reference subjects cannot carry " + std::to_string(x.cols()) +
                     " design columns and " + std::to_string(k) + " latents");
  Eigen::VectorXd spread = Eigen::VectorXd::Ones(n);
  std::optional<NaturalSpline> spread_spline;
  if (options.spread_df > 0) {
    spread_spline = NaturalSpline::for_data(age, options.spread_df);
    p.spread_knots = spread_spline->knots();
  }
  WeightedFit f;
  for (int round = 0; round < (spread_spline ? 3 : 1); ++round) {
    f = weighted_fit(x, codes, spread);
    if (!spread_spline) break;
    // g from the log of each subject's squared Mahalanobis norm of its raw residual; the geometric mean
    // of g over the reference is 1 (the scale stays in S).
    const Eigen::MatrixXd s = f.standardised_residuals.transpose() * f.standardised_residuals / p.error_df;
    const Eigen::LLT<Eigen::MatrixXd> llt(s);
    if (llt.info() != Eigen::Success) throw InputError("normative model: the residual covariance is singular");
    const Eigen::MatrixXd raw = codes - x * f.coefficients;
    Eigen::VectorXd log_norm(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::VectorXd e = raw.row(i).transpose();
      log_norm(i) = std::log(std::max(e.dot(llt.solve(e)), 1e-300));
    }
    const Eigen::MatrixXd b = spread_spline->basis(age);
    p.spread_coefficients = b.colPivHouseholderQr().solve(log_norm);
    const Eigen::VectorXd fitted = b * p.spread_coefficients;
    p.spread_offset = fitted.mean();
    spread = (fitted.array() - p.spread_offset).exp();
  }
  p.coefficients = f.coefficients;
  p.weighted_gram_inverse = f.gram_inverse;
  p.residual_covariance = f.standardised_residuals.transpose() * f.standardised_residuals / p.error_df;
  return NormativeModel(std::move(p));
}

NormativeModel::NormativeModel(NormativeParameters parameters) : p_(std::move(parameters)), mean_spline_(p_.mean_knots) {
  if (!p_.spread_knots.empty()) spread_spline_ = NaturalSpline(p_.spread_knots);
  const Eigen::Index design_columns = mean_spline_.size() + p_.covariates;
  const Eigen::Index k = p_.residual_covariance.rows();
  if (p_.covariates < 0 || p_.coefficients.rows() != design_columns || p_.coefficients.cols() != k || p_.residual_covariance.cols() != k ||
      p_.weighted_gram_inverse.rows() != design_columns || p_.weighted_gram_inverse.cols() != design_columns ||
      (spread_spline_ && p_.spread_coefficients.size() != spread_spline_->size()) || !(p_.error_df - static_cast<double>(k) + 1 >= 1))
    throw InputError("normative model: its parameters have inconsistent shapes");
  residual_llt_.compute(p_.residual_covariance);
  if (residual_llt_.info() != Eigen::Success) throw InputError("normative model: the residual covariance is singular");
}

double NormativeModel::spread(double age) const {
  if (!spread_spline_) return 1;
  return std::exp(spread_spline_->basis(age).dot(p_.spread_coefficients) - p_.spread_offset);
}

Eigen::RowVectorXd NormativeModel::design_row(double age, const Eigen::RowVectorXd& covariates) const {
  if (covariates.size() != p_.covariates)
    throw InputError("normative model: " + std::to_string(covariates.size()) + " covariates given, the model has " + std::to_string(p_.covariates));
  if (!(age >= age_min() && age <= age_max()))
    throw InputError("age " + short_text(age) + " lies outside the reference's range " + short_text(age_min()) + " to " +
                     short_text(age_max()) + "; the normative model does not extrapolate");
  Eigen::RowVectorXd row(mean_spline_.size() + p_.covariates);
  row.head(mean_spline_.size()) = mean_spline_.basis(age);
  if (p_.covariates > 0) row.tail(p_.covariates) = covariates;
  return row;
}

double NormativeModel::leverage(const Eigen::RowVectorXd& x) const { return x * p_.weighted_gram_inverse * x.transpose(); }

NormativeModel::Band NormativeModel::band(double age, const Eigen::RowVectorXd& covariates) const {
  const Eigen::RowVectorXd x = design_row(age, covariates);
  const double g = spread(age);
  Band b;
  b.mean = (x * p_.coefficients).transpose();
  b.sd = (p_.residual_covariance.diagonal() * (g + leverage(x))).cwiseSqrt();
  return b;
}

NormativeDeviation NormativeModel::deviation(double age, const Eigen::RowVectorXd& covariates, const Eigen::VectorXd& code) const {
  if (code.size() != latents()) throw InputError("normative model: a code of " + std::to_string(code.size()) + " latents, the model has " +
                                                 std::to_string(latents()));
  const Eigen::RowVectorXd x = design_row(age, covariates);
  const double g = spread(age), h0 = leverage(x) / g;
  NormativeDeviation r;
  r.expected = (x * p_.coefficients).transpose();
  const Eigen::VectorXd d = (code - r.expected) / std::sqrt(g);
  const double k = latents(), nu = p_.error_df;
  r.t2 = d.dot(residual_llt_.solve(d)) / (1 + h0);
  const double f = (nu - k + 1) * r.t2 / (k * nu), df2 = nu - k + 1;
  r.p_value = f_upper_tail(f, k, df2);
  r.f_percentile = 100 * boost::math::cdf(boost::math::fisher_f_distribution<double>(k, df2), f);
  r.t = d.array() / (p_.residual_covariance.diagonal().array() * (1 + h0)).sqrt();
  const boost::math::students_t_distribution<double> student(nu);
  r.t_p_value = r.t.unaryExpr([&](double t) { return 2 * boost::math::cdf(boost::math::complement(student, std::abs(t))); });
  return r;
}

}  // namespace ledvae
