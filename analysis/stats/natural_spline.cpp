#include "analysis/stats/natural_spline.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "analysis/core/errors.h"

namespace ledvae {

NaturalSpline::NaturalSpline(std::vector<double> knots) : knots_(std::move(knots)) {
  if (knots_.size() < 2) throw InputError("a natural spline needs at least 2 knots");
  for (size_t k = 1; k < knots_.size(); ++k)
    if (!(knots_[k] > knots_[k - 1])) throw InputError("natural spline knots must increase strictly");
}

NaturalSpline NaturalSpline::for_data(const Eigen::VectorXd& x, int degrees_of_freedom) {
  if (degrees_of_freedom < 1) throw InputError("a natural spline needs at least 1 degree of freedom");
  std::vector<double> sorted(x.data(), x.data() + x.size());
  std::sort(sorted.begin(), sorted.end());
  std::vector<double> unique_values = sorted;
  unique_values.erase(std::unique(unique_values.begin(), unique_values.end()), unique_values.end());
  if (static_cast<int>(unique_values.size()) < degrees_of_freedom + 1)
    throw InputError(std::to_string(unique_values.size()) + " distinct values cannot carry a natural spline of " +
                     std::to_string(degrees_of_freedom) + " degrees of freedom");
  const auto quantile = [&](double q) {  // R's type 7
    const double h = (static_cast<double>(sorted.size()) - 1) * q;
    const size_t lo = static_cast<size_t>(std::floor(h));
    const size_t hi = std::min(lo + 1, sorted.size() - 1);
    return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
  };
  std::vector<double> knots = {sorted.front()};
  for (int k = 1; k < degrees_of_freedom; ++k) knots.push_back(quantile(static_cast<double>(k) / degrees_of_freedom));
  knots.push_back(sorted.back());
  knots.erase(std::unique(knots.begin(), knots.end()), knots.end());  // ties in x can merge quantiles
  if (static_cast<int>(knots.size()) < degrees_of_freedom + 1)
    throw InputError("the values are too tied to place " + std::to_string(degrees_of_freedom - 1) + " interior knots");
  return NaturalSpline(knots);
}

Eigen::RowVectorXd NaturalSpline::basis(double x) const {
  const int K = size();
  const double first = knots_.front(), span = knots_.back() - first;
  // On t in [0, 1] over the boundary knots, so that the cubes stay of order one.
  const double t = (x - first) / span;
  std::vector<double> xi(knots_.size());
  for (size_t k = 0; k < knots_.size(); ++k) xi[k] = (knots_[k] - first) / span;
  const auto cube = [](double v) { return v > 0 ? v * v * v : 0.0; };
  const auto d = [&](int k) { return (cube(t - xi[static_cast<size_t>(k)]) - cube(t - xi.back())) / (xi.back() - xi[static_cast<size_t>(k)]); };
  Eigen::RowVectorXd b(K);
  b(0) = 1;
  b(1) = t;
  for (int k = 0; k + 2 < K; ++k) b(k + 2) = d(k) - d(K - 2);
  return b;
}

Eigen::MatrixXd NaturalSpline::basis(const Eigen::VectorXd& x) const {
  Eigen::MatrixXd b(x.size(), size());
  for (Eigen::Index i = 0; i < x.size(); ++i) b.row(i) = basis(x(i));
  return b;
}

}  // namespace ledvae
