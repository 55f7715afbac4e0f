#include "analysis/stats/gwas_summary.h"

#include <gtest/gtest.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>

#include "analysis/core/random.h"

namespace ledvae {
namespace {

// p-values of chi^2(1) statistics scaled by `inflation`: lambda_GC is that scale.
TEST(InflationAccumulator, LambdaIsTheMedianChiSquareOverItsNullValue) {
  const boost::math::chi_squared chi2(1);
  for (const double inflation : {1.0, 1.1, 0.9}) {
    InflationAccumulator acc;
    const int n = 200001;
    for (int i = 0; i < n; ++i) {
      const double u = (i + 0.5) / n;  // evenly spread null quantiles
      const double stat = inflation * boost::math::quantile(chi2, u);
      acc.add(-std::log10(boost::math::cdf(boost::math::complement(chi2, stat))));
    }
    EXPECT_NEAR(acc.lambda_gc(), inflation, 1e-4) << inflation;
  }
}

TEST(InflationAccumulator, ShareBelowFivePercentAndQqPoints) {
  InflationAccumulator acc;
  for (int i = 0; i < 1000; ++i) acc.add(-std::log10((i + 0.5) / 1000));
  acc.add(20);  // one p of 1e-20
  EXPECT_EQ(acc.count(), 1001);
  EXPECT_NEAR(acc.share_below_0_05(), 51.0 / 1001, 1e-12);
  const auto qq = acc.qq_points();
  ASSERT_FALSE(qq.empty());
  EXPECT_DOUBLE_EQ(qq.front().second, 20.0);
  EXPECT_NEAR(qq.front().first, -std::log10(0.5 / 1001), 1e-12);
  for (size_t k = 1; k < qq.size(); ++k) EXPECT_LE(qq[k].second, qq[k - 1].second);
  EXPECT_TRUE(std::isnan(InflationAccumulator().lambda_gc()));
}

TEST(ClumpByDistance, TheStrongestLeadsAndTakesItsWindow) {
  std::vector<Association> hits = {
      {"1", "a", 1000000, 9, 0.3}, {"1", "b", 1300000, 12, 0.4}, {"1", "c", 1900000, 8, 0.2},
      {"2", "d", 1300000, 7, 0.2}, {"1", "e", 1750000, 6, 0.1}};
  const std::vector<Lead> leads = clump_by_distance(hits, 500000);
  ASSERT_EQ(leads.size(), 3u);
  EXPECT_EQ(leads[0].variant.id, "b");  // takes a (300 kb) and e (450 kb)
  EXPECT_EQ(leads[0].clump_size, 3);
  EXPECT_EQ(leads[1].variant.id, "c");  // 600 kb from b: its own lead
  EXPECT_EQ(leads[2].variant.id, "d");  // another chromosome
}

}  // namespace
}  // namespace ledvae
