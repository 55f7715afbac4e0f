#include "analysis/stats/multiplicity.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"

namespace ledvae {
namespace {

Eigen::VectorXd family() {
  Eigen::VectorXd p(8);
  p << 0.01, 0.04, 0.03, 0.005, 0.2, 0.5, 0.001, 0.049;
  return p;
}

void expect_near_all(const Eigen::VectorXd& value, std::initializer_list<double> oracle, double tolerance) {
  ASSERT_EQ(value.size(), static_cast<Eigen::Index>(oracle.size()));
  Eigen::Index i = 0;
  for (double o : oracle) EXPECT_NEAR(value[i++], o, tolerance) << "entry " << i;
}

// Oracles: SciPy 1.10.1 (BH) and R's p.adjust (tests/oracles/stats_oracles.R).
TEST(Multiplicity, MatchesTheOracles) {
  expect_near_all(adjust_p_values(family(), Adjustment::BenjaminiHochberg),
                  {0.026667, 0.064, 0.06, 0.02, 0.228571, 0.5, 0.008, 0.065333}, 1e-6);
  expect_near_all(adjust_p_values(family(), Adjustment::BenjaminiYekutieli),
                  {0.07247619048, 0.17394285714, 0.16307142857, 0.05435714286, 0.62122448980, 1.0, 0.02174285714,
                   0.17756666667}, 1e-10);
  expect_near_all(adjust_p_values(family(), Adjustment::Holm), {0.060, 0.160, 0.150, 0.035, 0.400, 0.500, 0.008, 0.160}, 1e-12);
  expect_near_all(adjust_p_values(family(), Adjustment::Bonferroni), {0.080, 0.320, 0.240, 0.040, 1.0, 1.0, 0.008, 0.392}, 1e-12);
}

TEST(Multiplicity, RefusesValuesOutsideTheUnitInterval) {
  Eigen::VectorXd p = family();
  p[3] = 1.5;
  EXPECT_THROW(adjust_p_values(p, Adjustment::BenjaminiHochberg), InputError);
  EXPECT_THROW(parse_adjustment("fdr2"), UsageError);
}

// Families of 100 tests, 80 true nulls (uniform p) and 20 alternatives (p = u^8): the false discovery
// proportion of BH at q = 0.1 averages at most 0.1 (in fact about 0.8 * 0.1), and at most 0.1 for BY.
TEST(Multiplicity, BenjaminiHochbergControlsTheFalseDiscoveryRate) {
  const int families = 1000, m = 100, nulls = 80;
  double fdp_bh = 0, fdp_by = 0;
  for (int f = 0; f < families; ++f) {
    Rng rng = Rng::stream(314, static_cast<std::uint64_t>(f));
    Eigen::VectorXd p(m);
    for (int i = 0; i < m; ++i) p[i] = i < nulls ? rng.uniform() : std::pow(rng.uniform(), 8.0);
    for (int method = 0; method < 2; ++method) {
      const Eigen::VectorXd q = adjust_p_values(p, method == 0 ? Adjustment::BenjaminiHochberg : Adjustment::BenjaminiYekutieli);
      int discoveries = 0, false_discoveries = 0;
      for (int i = 0; i < m; ++i)
        if (q[i] <= 0.1) {
          ++discoveries;
          false_discoveries += i < nulls;
        }
      const double fdp = discoveries ? false_discoveries / double(discoveries) : 0.0;
      (method == 0 ? fdp_bh : fdp_by) += fdp / families;
    }
  }
  std::printf("mean false discovery proportion at q = 0.1: BH %.4f, BY %.4f\n", fdp_bh, fdp_by);
  EXPECT_LE(fdp_bh, 0.1);
  EXPECT_GT(fdp_bh, 0.05);  // not trivially conservative
  EXPECT_LE(fdp_by, fdp_bh);
}

}  // namespace
}  // namespace ledvae
