// Univariate normality tests with estimated mean and variance. Each takes the sample (any order) and
// returns the statistic and its p-value; InputError for too few values, non-finite values or a constant.
#pragma once
#include <Eigen/Core>
#include <string>

namespace ledvae {

struct TestResult {
  double statistic = 0;
  double p_value = 1;
  std::string note;  // a caveat on the p-value (extrapolation, small sample), empty if none
};

// Shapiro-Wilk W with Royston's approximation (AS R94, as R shapiro.test / SciPy shapiro), 3 <= n;
// above n = 5000 W is exact but the p-value is an extrapolation (said in the note).
TestResult shapiro_wilk(const Eigen::Ref<const Eigen::VectorXd>& x);

// Anderson-Darling A^2 against N(mean, sd^2), modified Z = A^2 (1 + 0.75/n + 2.25/n^2) and Stephens'
// piecewise p-value (breakpoints 0.2, 0.34, 0.6), as R nortest::ad.test; n >= 8.
struct AndersonDarlingResult {
  double a2 = 0, z = 0, p_value = 1;
};
AndersonDarlingResult anderson_darling(const Eigen::Ref<const Eigen::VectorXd>& x);

// D'Agostino-Pearson K^2 = Z(skewness)^2 + Z(kurtosis)^2 ~ chi^2(2), as SciPy normaltest; n >= 8,
// with a note below n = 20 where the kurtosis approximation is poor.
TestResult dagostino_pearson(const Eigen::Ref<const Eigen::VectorXd>& x);

// Lilliefors: D = sup |F_n - Phi((x - mean) / sd)|, p-value by Dallal-Wilkinson (1986) with the
// Stephens-type correction above p = 0.1, as R nortest::lillie.test; n >= 5.
TestResult lilliefors(const Eigen::Ref<const Eigen::VectorXd>& x);

// sup |F_n - Phi| of values that are already standardised (no re-estimation): the KS distance to N(0,1).
double ks_distance_to_standard_normal(const Eigen::Ref<const Eigen::VectorXd>& z);

}  // namespace ledvae
