// The natural cubic spline basis: R's knot placement, linear beyond the boundary knots, a cubic with
// continuous second derivative inside, and the linear functions in its span.
#include <gtest/gtest.h>

#include <Eigen/QR>

#include "analysis/core/errors.h"
#include "analysis/stats/natural_spline.h"

namespace ledvae {
namespace {

TEST(NaturalSpline, KnotsAtRsQuantilesOfTheData) {
  Eigen::VectorXd x(10);
  for (int i = 0; i < 10; ++i) x(i) = 10 - i;  // 1..10, unsorted
  const NaturalSpline s = NaturalSpline::for_data(x, 3);
  // R: quantile(1:10, c(1/3, 2/3)) = 4, 7 (type 7); boundary knots range(x)
  ASSERT_EQ(s.knots().size(), 4u);
  EXPECT_DOUBLE_EQ(s.knots()[0], 1);
  EXPECT_DOUBLE_EQ(s.knots()[1], 4);
  EXPECT_DOUBLE_EQ(s.knots()[2], 7);
  EXPECT_DOUBLE_EQ(s.knots()[3], 10);
  EXPECT_EQ(s.size(), 4);
  EXPECT_EQ(NaturalSpline::for_data(x, 1).size(), 2);  // 1, x
  EXPECT_THROW(NaturalSpline::for_data(Eigen::VectorXd::Constant(5, 3.0), 2), InputError);
}

TEST(NaturalSpline, LinearBeyondTheBoundaryKnotsCubicWithContinuousCurvatureInside) {
  const NaturalSpline s({0, 1.5, 2, 4, 7});
  const double h = 1e-3;
  auto second_difference = [&](double x) -> Eigen::RowVectorXd { return (s.basis(x + h) - 2 * s.basis(x) + s.basis(x - h)) / (h * h); };
  for (double x : {-3.0, -0.5, 7.5, 12.0}) EXPECT_LT(second_difference(x).cwiseAbs().maxCoeff(), 1e-6) << x;  // linear outside
  bool curved = false;
  for (double x : {0.7, 1.7, 3.0, 5.5}) curved = curved || second_difference(x).cwiseAbs().maxCoeff() > 1e-3;
  EXPECT_TRUE(curved);
  for (double knot : {1.5, 2.0, 4.0})  // C2: the curvature just left and just right of a knot agree
    EXPECT_LT((second_difference(knot - 0.01) - second_difference(knot + 0.01)).cwiseAbs().maxCoeff(), 0.05) << knot;
  // Between two knots every basis function is one cubic: the fourth difference vanishes.
  const double q = 0.05;
  for (double x : {0.5, 3.0, 5.5}) {
    const Eigen::RowVectorXd fourth = s.basis(x + 2 * q) - 4 * s.basis(x + q) + 6 * s.basis(x) - 4 * s.basis(x - q) + s.basis(x - 2 * q);
    EXPECT_LT(fourth.cwiseAbs().maxCoeff(), 1e-9) << x;
  }
}

TEST(NaturalSpline, SpansTheLinearFunctionsAndFitsANaturalCubic) {
  const NaturalSpline s({0, 2, 5, 9, 10});
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(200, -2, 12);
  const Eigen::MatrixXd b = s.basis(x);
  const Eigen::VectorXd line = 3 - 0.7 * x.array();
  EXPECT_LT((b * b.colPivHouseholderQr().solve(line) - line).cwiseAbs().maxCoeff(), 1e-10);
  // A natural cubic spline with these knots, built from ESL's truncated powers by hand, is fitted exactly;
  // the cubic x^3 is not one (it curves beyond the boundary knots).
  const auto cube = [](double v) { return v > 0 ? v * v * v : 0.0; };
  Eigen::VectorXd natural(x.size()), plain_cubic = x.array().cube();
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double t = x(i);
    // sum c_k (t - xi_k)^3_+ with sum c_k = 0 and sum c_k xi_k = 0: linear beyond the last knot
    const double c[5] = {1, -3, 4, -2.5, 0};
    double c4 = 0, c5 = 0;  // solve the last two so that both conditions hold
    const double knots[5] = {0, 2, 5, 9, 10};
    double sum = 0, moment = 0;
    for (int k = 0; k < 3; ++k) { sum += c[k]; moment += c[k] * knots[k]; }
    c5 = (moment - sum * knots[3]) / (knots[3] - knots[4]);  // c4 + c5 = -sum, c4 xi4 + c5 xi5 = -moment
    c4 = -sum - c5;
    double v = 0.4 + 0.1 * t;
    for (int k = 0; k < 3; ++k) v += c[k] * cube(t - knots[k]);
    v += c4 * cube(t - knots[3]) + c5 * cube(t - knots[4]);
    natural(i) = v;
  }
  EXPECT_LT((b * b.colPivHouseholderQr().solve(natural) - natural).cwiseAbs().maxCoeff(), 1e-8 * natural.cwiseAbs().maxCoeff());
  EXPECT_GT((b * b.colPivHouseholderQr().solve(plain_cubic) - plain_cubic).cwiseAbs().maxCoeff(), 1.0);
}

}  // namespace
}  // namespace ledvae
