#include "analysis/stats/group_tests.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"

namespace ledvae {
namespace {

double relative(double value, double oracle) { return std::fabs(value - oracle) / std::fabs(oracle); }

// The Hotelling oracle data (oracle values computed with SciPy 1.10.1).
void hotelling_groups(Eigen::MatrixXd& a, Eigen::MatrixXd& b) {
  a.resize(12, 3);
  b.resize(10, 3);
  for (int i = 0; i < 12; ++i) a.row(i) << std::sin(i), std::cos(2 * i), (i % 5) / 5.0;
  for (int i = 0; i < 10; ++i) b.row(i) << std::sin(i) + 0.6, std::cos(2 * i) + 0.2, ((3 * i) % 7) / 7.0;
}

TEST(Hotelling, MatchesTheSpecOracle) {
  Eigen::MatrixXd a, b;
  hotelling_groups(a, b);
  const HotellingResult r = hotelling_two_sample(a, b);
  EXPECT_LT(relative(r.t2, 7.0591636), 1e-6);
  EXPECT_LT(relative(r.f, 2.1177491), 1e-6);
  EXPECT_DOUBLE_EQ(r.df1, 3.0);
  EXPECT_DOUBLE_EQ(r.df2, 18.0);
  EXPECT_LT(relative(r.p_value, 0.1336289), 1e-5);
}

TEST(Hotelling, PermutationPLandsNearTheFPAndIsReproducible) {
  Eigen::MatrixXd a, b;
  hotelling_groups(a, b);
  PermutationOptions o;
  o.permutations = 9999;
  o.seed = 42;
  o.threads = 2;
  const PermutationResult r = hotelling_permutation(a, b, CovarianceMethod::Pooled, o);
  EXPECT_NEAR(r.p_value, 0.134, 0.012);  // sd of a p estimate from 9,999 permutations: 0.0034
  EXPECT_DOUBLE_EQ(r.p_value, (r.at_least_as_extreme + 1) / 10000.0);
  o.threads = 1;
  EXPECT_EQ(hotelling_permutation(a, b, CovarianceMethod::Pooled, o).at_least_as_extreme, r.at_least_as_extreme);
}

TEST(Hotelling, RefusesSmallGroupsAndSingularCovariance) {
  Eigen::MatrixXd a, b;
  hotelling_groups(a, b);
  EXPECT_THROW(hotelling_two_sample(a, b.topRows(3)), InputError);
  Eigen::MatrixXd sa = a, sb = b;
  sa.col(2) = sa.col(0) + sa.col(1);
  sb.col(2) = sb.col(0) + sb.col(1);
  try {
    hotelling_two_sample(sa, sb);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("shrinkage"), std::string::npos) << e.what();
  }
  const HotellingResult shrunk = hotelling_two_sample(sa, sb, CovarianceMethod::Shrinkage);
  EXPECT_GT(shrunk.shrinkage, 0.0);
  EXPECT_TRUE(std::isfinite(shrunk.t2));
}

// Oracle: scikit-learn's ledoit_wolf (tests/oracles/stats_oracles.py).
TEST(LedoitWolf, MatchesScikitLearn) {
  Eigen::MatrixXd R(25, 3);
  for (int i = 0; i < 25; ++i) R.row(i) << std::sin(i), std::cos(2 * i), ((3 * i) % 7) / 7.0;
  const ShrunkCovariance s = ledoit_wolf(R.rowwise() - R.colwise().mean());
  EXPECT_NEAR(s.intensity, 0.3008956268481174, 1e-12);
  EXPECT_NEAR(s.covariance(0, 0), 0.4597101667304566, 1e-12);
  EXPECT_NEAR(s.covariance(0, 1), 0.0017174764307615977, 1e-12);
}

// Oracles: statsmodels MANOVA (tests/oracles/stats_oracles.py).
struct Design {
  Eigen::MatrixXd Y, intercept_only, groups_only, covariates, covariates_and_groups;
};
Design manova_design() {
  Design d;
  const int n = 36;
  d.Y.resize(n, 3);
  d.intercept_only = Eigen::MatrixXd::Ones(n, 1);
  d.groups_only.resize(n, 3);
  d.covariates.resize(n, 3);
  d.covariates_and_groups.resize(n, 5);
  for (int i = 0; i < n; ++i) {
    const int g = i % 3, age = (11 * i) % 13, sex = (i / 2) % 2;
    d.Y.row(i) << std::sin(i) + 0.3 * g, std::cos(1.7 * i) + 0.05 * age, ((5 * i) % 7) / 7.0 + 0.1 * g * g + 0.2 * sex;
    d.groups_only.row(i) << 1, g == 1, g == 2;
    d.covariates.row(i) << 1, age, sex;
    d.covariates_and_groups.row(i) << 1, age, sex, g == 1, g == 2;
  }
  return d;
}

void expect_linear(const LinearHypothesisResult& r, const double (&pillai)[5], const double (&wilks)[5]) {
  EXPECT_LT(relative(r.pillai, pillai[0]), 1e-9);
  EXPECT_LT(relative(r.pillai_f, pillai[1]), 1e-9);
  EXPECT_DOUBLE_EQ(r.pillai_df1, pillai[2]);
  EXPECT_DOUBLE_EQ(r.pillai_df2, pillai[3]);
  EXPECT_LT(relative(r.pillai_p, pillai[4]), 1e-7);
  EXPECT_LT(relative(r.wilks, wilks[0]), 1e-9);
  EXPECT_LT(relative(r.wilks_f, wilks[1]), 1e-9);
  EXPECT_DOUBLE_EQ(r.wilks_df1, wilks[2]);
  EXPECT_NEAR(r.wilks_df2, wilks[3], 1e-9);
  EXPECT_LT(relative(r.wilks_p, wilks[4]), 1e-7);
}

TEST(LinearHypothesis, OneWayManovaMatchesStatsmodels) {
  const Design d = manova_design();
  expect_linear(multivariate_linear_hypothesis(d.Y, d.intercept_only, d.groups_only),
                {0.5188911449084277, 3.7369561730700926, 6, 64, 0.0030027424215981926},
                {0.4846023773863683, 4.51055466892713, 6, 62, 0.0007470503692569777});
}

TEST(LinearHypothesis, MancovaMatchesStatsmodels) {
  const Design d = manova_design();
  expect_linear(multivariate_linear_hypothesis(d.Y, d.covariates, d.covariates_and_groups),
                {0.5298657455269054, 3.6041997111128636, 6, 60, 0.00406216831144739},
                {0.47482481041711644, 4.361794730494574, 6, 58, 0.0010624842958131388});
}

TEST(LinearHypothesis, TwoGroupsEqualHotelling) {
  Eigen::MatrixXd a, b;
  hotelling_groups(a, b);
  Eigen::MatrixXd Y(22, 3), X0 = Eigen::MatrixXd::Ones(22, 1), X1(22, 2);
  Y << a, b;
  for (int i = 0; i < 22; ++i) X1.row(i) << 1, i < 12;
  const LinearHypothesisResult r = multivariate_linear_hypothesis(Y, X0, X1);
  EXPECT_LT(relative(r.wilks_f, 2.1177491), 1e-6);
  EXPECT_LT(relative(r.pillai_p, 0.1336289), 1e-5);
}

TEST(Welch, MatchesScipy) {
  Eigen::VectorXd a(12), b(17);
  for (int i = 0; i < 12; ++i) a[i] = std::sin(i) + 0.5;
  for (int i = 0; i < 17; ++i) b[i] = std::cos(1.3 * i);
  const WelchResult r = welch_t(a, b);
  EXPECT_LT(relative(r.t, 1.734793099336709), 1e-10);
  EXPECT_LT(relative(r.p_value, 0.09580398784336554), 1e-8);
  EXPECT_LT(relative(r.df, 23.631348107994917), 1e-10);
  EXPECT_LT(relative(r.cohens_d, 0.6557057353730181), 1e-10);
}

// Calibration (the acceptance): 500 null data sets of normal codes, groups of 30 and 40,
// kappa = 5; the F test and the permutation test each reject at alpha = 0.05 in [0.03, 0.07].
TEST(Calibration, HotellingFAndPermutationHoldTheirLevel) {
  const int sets = 500;
  int f_rejected = 0, permutation_rejected = 0, freedman_lane_rejected = 0;
  for (int s = 0; s < sets; ++s) {
    Rng rng = Rng::stream(2026, static_cast<std::uint64_t>(s));
    Eigen::MatrixXd a(30, 5), b(40, 5);
    for (Eigen::Index i = 0; i < a.size(); ++i) a.data()[i] = rng.normal();
    for (Eigen::Index i = 0; i < b.size(); ++i) b.data()[i] = rng.normal();
    f_rejected += hotelling_two_sample(a, b).p_value < 0.05;
    PermutationOptions o;
    o.permutations = 199;
    o.seed = static_cast<std::uint64_t>(s);
    o.threads = 2;
    permutation_rejected += hotelling_permutation(a, b, CovarianceMethod::Pooled, o).p_value <= 0.05;
    if (s < 200) {  // with a null covariate, through the Freedman-Lane route
      Eigen::MatrixXd Y(70, 5), X0(70, 2), X1(70, 3);
      Y << a, b;
      for (int i = 0; i < 70; ++i) {
        const double age = rng.normal();
        X0.row(i) << 1, age;
        X1.row(i) << 1, age, i < 30;
      }
      freedman_lane_rejected += linear_hypothesis_permutation(Y, X0, X1, o).p_value <= 0.05;
    }
  }
  std::printf("null rejection at 0.05: F %.3f, permutation %.3f, Freedman-Lane %.3f\n", f_rejected / double(sets),
              permutation_rejected / double(sets), freedman_lane_rejected / 200.0);
  EXPECT_GE(f_rejected / double(sets), 0.03);
  EXPECT_LE(f_rejected / double(sets), 0.07);
  EXPECT_GE(permutation_rejected / double(sets), 0.03);
  EXPECT_LE(permutation_rejected / double(sets), 0.07);
  EXPECT_GE(freedman_lane_rejected / 200.0, 0.02);
  EXPECT_LE(freedman_lane_rejected / 200.0, 0.085);
}

// Where shrinkage is needed (8 latents, groups of 5: the pooled covariance is singular) T^2 of the shrunk
// covariance has no F distribution, but its permutation p-value keeps the level.
TEST(Calibration, ShrinkageHotellingPermutationHoldsItsLevel) {
  const int sets = 500;
  int f_rejected = 0, permutation_rejected = 0;
  for (int s = 0; s < sets; ++s) {
    Rng rng = Rng::stream(4242, static_cast<std::uint64_t>(s));
    Eigen::MatrixXd a(5, 8), b(5, 8);
    for (Eigen::Index i = 0; i < a.size(); ++i) a.data()[i] = rng.normal();
    for (Eigen::Index i = 0; i < b.size(); ++i) b.data()[i] = rng.normal();
    const HotellingResult h = hotelling_two_sample(a, b, CovarianceMethod::Shrinkage);
    f_rejected += h.p_value < 0.05;
    PermutationOptions o;
    o.permutations = 199;
    o.seed = static_cast<std::uint64_t>(s);
    permutation_rejected += hotelling_permutation(a, b, CovarianceMethod::Shrinkage, o).p_value <= 0.05;
  }
  std::printf("null rejection at 0.05 with shrinkage: F %.3f (not a valid p-value here), permutation %.3f\n",
              f_rejected / double(sets), permutation_rejected / double(sets));
  EXPECT_GE(permutation_rejected / double(sets), 0.03);
  EXPECT_LE(permutation_rejected / double(sets), 0.07);
}

TEST(Calibration, HotellingDetectsAShift) {
  int rejected = 0;
  for (int s = 0; s < 100; ++s) {
    Rng rng = Rng::stream(11, static_cast<std::uint64_t>(s));
    Eigen::MatrixXd a(30, 5), b(40, 5);
    for (Eigen::Index i = 0; i < a.size(); ++i) a.data()[i] = rng.normal();
    for (Eigen::Index i = 0; i < b.size(); ++i) b.data()[i] = rng.normal();
    a.col(0).array() += 1.0;
    rejected += hotelling_two_sample(a, b).p_value < 0.05;
  }
  EXPECT_GE(rejected, 85);  // power of T^2 at a one-sd shift in one of 5 variables is about 0.95
}

}  // namespace
}  // namespace ledvae
