// A natural cubic spline basis in one variable (Hastie, Tibshirani & Friedman, ESL 2nd ed., eq. 5.4-5.5):
// cubic between the knots, linear beyond the first and last (boundary) knots; K knots give K functions,
// the constant, x and K - 2 truncated-power terms, spanning the same space as R's splines::ns plus an intercept.
#pragma once
#include <Eigen/Core>
#include <vector>

namespace ledvae {

class NaturalSpline {
 public:
  // Knots strictly increasing, at least 2 (2: the basis is 1, x).
  explicit NaturalSpline(std::vector<double> knots);
  // For `degrees_of_freedom` >= 1 beside the intercept (R's ns(x, df)): the boundary knots at the range of
  // x and df - 1 interior knots at its quantiles (type-7, as R's quantile). InputError when x has fewer
  // distinct values than the knots need.
  static NaturalSpline for_data(const Eigen::VectorXd& x, int degrees_of_freedom);

  int size() const { return static_cast<int>(knots_.size()); }  // basis functions, the constant included
  const std::vector<double>& knots() const { return knots_; }
  Eigen::RowVectorXd basis(double x) const;
  Eigen::MatrixXd basis(const Eigen::VectorXd& x) const;  // one row per value

 private:
  std::vector<double> knots_;
};

}  // namespace ledvae
