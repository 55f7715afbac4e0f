#include "analysis/stats/normality.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"

namespace ledvae {
namespace {

Eigen::VectorXd log_one_to(int n) {
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) y[i] = std::log(i + 1.0);
  return y;
}

Eigen::VectorXd heights() {
  Eigen::VectorXd x(11);
  x << 148, 154, 158, 160, 161, 162, 166, 170, 182, 195, 236;
  return x;
}

double relative(double value, double oracle) { return std::fabs(value - oracle) / std::fabs(oracle); }

// Oracles: SciPy 1.10.1 and tests/oracles/stats_oracles.{py,R}. SciPy's swilk
// runs in single precision, so its p-values carry ~1e-6 relative noise of their own.
TEST(ShapiroWilk, MatchesTheSpecOracles) {
  const TestResult a = shapiro_wilk(heights());
  EXPECT_NEAR(a.statistic, 0.7888148, 1e-6);
  EXPECT_LT(relative(a.p_value, 0.0067038), 1e-5);
  const TestResult b = shapiro_wilk(log_one_to(30));
  EXPECT_NEAR(b.statistic, 0.8762627, 1e-6);
  EXPECT_LT(relative(b.p_value, 0.0023164), 1e-5);
}

TEST(ShapiroWilk, MatchesScipyOnTheSmallSampleBranches) {
  const struct { int n; double w, p; } cases[] = {
      {3, 0.7862213850021362, 0.08201143145561218}, {5, 0.9184870719909668, 0.5202270150184631},
      {7, 0.900579035282135, 0.33450180292129517}, {20, 0.9600644111633301, 0.5451371073722839}};
  for (const auto& c : cases) {
    Eigen::VectorXd x(c.n);
    for (int i = 0; i < c.n; ++i) x[i] = std::sin(1.7 * i) + 0.1 * i;
    const TestResult r = shapiro_wilk(x);
    EXPECT_NEAR(r.statistic, c.w, 1e-6) << "n = " << c.n;
    EXPECT_LT(relative(r.p_value, c.p), 1e-4) << "n = " << c.n;
  }
}

TEST(ShapiroWilk, IsInvariantToOrderShiftAndScale) {
  Eigen::VectorXd x = heights();
  const double w = shapiro_wilk(x).statistic;
  Eigen::VectorXd y = (x.reverse().array() * 3.5 - 100.0).matrix();
  EXPECT_NEAR(shapiro_wilk(y).statistic, w, 1e-12);
}

TEST(AndersonDarling, MatchesTheSpecOracle) {
  const AndersonDarlingResult r = anderson_darling(log_one_to(30));
  EXPECT_LT(relative(r.a2, 1.141960), 1e-5);
  EXPECT_LT(relative(r.z, 1.173363), 1e-5);
  EXPECT_LT(relative(r.p_value, 0.0046105), 1e-5);  // R: 0.004610479
  EXPECT_LT(relative(r.p_value, 0.004610479), 1e-6);
}

// One value 40 sd out (ln 1..1600 and 1000): the CDF terms must be summed in log space, or log(Phi(-40))
// underflows to -inf. Oracle: scipy.stats.anderson (SciPy 1.10.1, norm.logcdf / logsf).
TEST(AndersonDarling, StaysFiniteAndExactFortySdOut) {
  Eigen::VectorXd x(1601);
  for (int i = 0; i < 1600; ++i) x[i] = std::log(i + 1.0);
  x[1600] = 1000;
  const AndersonDarlingResult r = anderson_darling(x);
  ASSERT_TRUE(std::isfinite(r.a2));
  EXPECT_NEAR(r.a2, 568.650801705, 568.650801705 * 1e-9);
  EXPECT_LT(r.p_value, 1e-20);
}

TEST(DAgostinoPearson, MatchesTheSpecOracle) {
  const TestResult r = dagostino_pearson(log_one_to(30));
  EXPECT_LT(relative(r.statistic, 10.243893), 1e-6);
  EXPECT_LT(relative(r.p_value, 0.0059644), 1e-5);
  EXPECT_TRUE(r.note.empty());
  EXPECT_FALSE(dagostino_pearson(heights().head(10)).note.empty());
}

TEST(Lilliefors, MatchesRNortest) {
  const TestResult a = lilliefors(log_one_to(30));  // R: D = 0.14161666, p = 0.1296351
  EXPECT_LT(relative(a.statistic, 0.14161666), 1e-7);
  EXPECT_LT(relative(a.p_value, 0.1296351), 1e-6);
  const TestResult b = lilliefors(heights());  // R: D = 0.25921536, p = 0.03740762
  EXPECT_LT(relative(b.statistic, 0.25921536), 1e-7);
  EXPECT_LT(relative(b.p_value, 0.03740762), 1e-6);
}

TEST(KsDistance, IsTheLargestGapToPhi) {
  Eigen::VectorXd z(1);
  z << 0.0;  // F_n jumps from 0 to 1 at 0 where Phi = 0.5
  EXPECT_NEAR(ks_distance_to_standard_normal(z), 0.5, 1e-15);
}

TEST(NormalityTests, RefuseDegenerateInput) {
  Eigen::VectorXd constant = Eigen::VectorXd::Constant(20, 2.0);
  EXPECT_THROW(shapiro_wilk(constant), InputError);
  EXPECT_THROW(anderson_darling(heights().head(7)), InputError);
  Eigen::VectorXd with_nan = log_one_to(20);
  with_nan[4] = std::nan("");
  try {
    lilliefors(with_nan);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("value 5"), std::string::npos) << e.what();
  }
}

// Calibration: on Gaussian samples each test rejects at close to its nominal 5 %; on a two-component
// mixture (means -2 and 2, unit sd, n = 200) each rejects nearly always.
TEST(NormalityTests, RejectAtTheNominalRateUnderTheNullAndRejectAMixture) {
  const int sets = 2000, n = 50;
  int rejected[4] = {0, 0, 0, 0};
  for (int s = 0; s < sets; ++s) {
    Rng rng = Rng::stream(20261212, static_cast<std::uint64_t>(s));
    Eigen::VectorXd x(n);
    for (int i = 0; i < n; ++i) x[i] = rng.normal();
    rejected[0] += shapiro_wilk(x).p_value < 0.05;
    rejected[1] += anderson_darling(x).p_value < 0.05;
    rejected[2] += dagostino_pearson(x).p_value < 0.05;
    rejected[3] += lilliefors(x).p_value < 0.05;
  }
  std::printf("Gaussian n = 50, rejection at 0.05: SW %.4f AD %.4f DP %.4f Lilliefors %.4f\n", rejected[0] / double(sets),
              rejected[1] / double(sets), rejected[2] / double(sets), rejected[3] / double(sets));
  for (int t = 0; t < 4; ++t) {
    const double rate = rejected[t] / static_cast<double>(sets);
    EXPECT_GT(rate, 0.035) << "test " << t;
    EXPECT_LT(rate, 0.065) << "test " << t;
  }
  int mixture_rejected[4] = {0, 0, 0, 0};
  const int mixtures = 100, m = 200;
  for (int s = 0; s < mixtures; ++s) {
    Rng rng = Rng::stream(7, static_cast<std::uint64_t>(s));
    Eigen::VectorXd x(m);
    for (int i = 0; i < m; ++i) x[i] = rng.normal() + (i % 2 ? 2.0 : -2.0);
    mixture_rejected[0] += shapiro_wilk(x).p_value < 0.05;
    mixture_rejected[1] += anderson_darling(x).p_value < 0.05;
    mixture_rejected[2] += dagostino_pearson(x).p_value < 0.05;
    mixture_rejected[3] += lilliefors(x).p_value < 0.05;
  }
  std::printf("mixture n = 200, rejected of 100: SW %d AD %d DP %d Lilliefors %d\n", mixture_rejected[0], mixture_rejected[1],
              mixture_rejected[2], mixture_rejected[3]);
  for (int t = 0; t < 4; ++t) EXPECT_GE(mixture_rejected[t], 90) << "test " << t;
}

}  // namespace
}  // namespace ledvae
