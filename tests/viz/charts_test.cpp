#include "viz/charts.h"

#include <gtest/gtest.h>

#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"
#include "test_support.h"
#include "viz/display.h"

namespace ledvae {
namespace {

TEST(Charts, HistogramCountsAndDensity) {
  Eigen::VectorXd v(6);
  v << -10, -0.5, 0.1, 0.2, 0.9, 10;  // the two outliers land in the end bins
  const HistogramDensity h = histogram_density(v, 4, -2, 2);
  EXPECT_EQ(h.counts, (std::vector<long>{1, 1, 3, 1}));
  EXPECT_DOUBLE_EQ(h.centres[0], -1.5);
  double integral = 0;
  for (double d : h.density) integral += d * 1.0;
  EXPECT_NEAR(integral, 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(h.density[2], 3.0 / 6.0);
}

TEST(Charts, DistributionSeriesEndWithTheDashedStandardNormal) {
  Rng rng(3);
  Eigen::VectorXd a(2000), b(2000);
  for (int i = 0; i < 2000; ++i) {
    a[i] = rng.normal();
    b[i] = rng.normal();
  }
  const auto series = distribution_series({"nose_1", "nose_2"}, {a, b}, {{200, 0, 0}, {0, 0, 200}}, 24, 4.0);
  ASSERT_EQ(series.size(), 3u);
  EXPECT_EQ(series[0].label, "nose_1");
  EXPECT_EQ(series[0].x.size(), 24u);
  EXPECT_TRUE(series[2].dashed);
  EXPECT_NEAR(series[2].y[100], 1.0 / std::sqrt(2 * M_PI), 1e-12);  // x = 0 is the middle sample
  // A Gaussian sample's histogram follows the reference: the bin at 0 holds about phi(0) = 0.399.
  EXPECT_NEAR(series[0].y[12], 0.399, 0.05);
}

TEST(Charts, QqSeriesPairsSortedValuesWithNormalQuantiles) {
  Eigen::VectorXd v(4);
  v << 3, -1, 0.5, 2;
  const auto series = qq_series({"a"}, {v}, {{0, 0, 0}});
  ASSERT_EQ(series.size(), 2u);
  EXPECT_TRUE(series[0].points);
  EXPECT_EQ(series[0].y, (std::vector<double>{-1, 0.5, 2, 3}));
  EXPECT_NEAR(series[0].x[0], -1.1503493803760083, 1e-12);  // Phi^-1(0.125)
  EXPECT_NEAR(series[0].x[3], 1.1503493803760083, 1e-12);
  EXPECT_TRUE(series[1].dashed);
  EXPECT_EQ(series[1].x, series[1].y);
}

int decoded_non_white(const std::filesystem::path& png, int width, int height) {
  const testing::PngImage image = testing::read_png(png);
  EXPECT_EQ(image.width, width);
  EXPECT_EQ(image.height, height);
  int non_white = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const unsigned char* p = image.at(x, y);
      non_white += p[0] < 230 || p[1] < 230 || p[2] < 230;
    }
  return non_white;
}

TEST(Charts, GridOfPanelsHasColumnsTimesPanelSize) {
  if (!display_available()) GTEST_SKIP() << "no X display; run the suite under xvfb-run -a";
  testing::ScratchDir dir;
  const Eigen::VectorXd a = Eigen::VectorXd::LinSpaced(300, -2, 2);
  std::vector<ChartPanel> panels;
  for (int i = 0; i < 5; ++i) panels.push_back({"panel " + std::to_string(i), distribution_series({"a"}, {a}, {{200, 0, 0}})});
  ChartOptions panel;
  panel.width = 200;
  panel.height = 150;
  render_line_chart_grid_png(panels, 3, dir / "grid.png", panel);  // 5 panels in 3 columns: 2 rows
  EXPECT_GT(decoded_non_white(dir / "grid.png", 600, 300), 600 * 300 / 50);
  EXPECT_THROW(render_line_chart_grid_png({}, 3, dir / "none.png", panel), InputError);
}

TEST(Charts, LineAndBarChartsRenderAtTheRequestedSize) {
  if (!display_available()) GTEST_SKIP() << "no X display; run the suite under xvfb-run -a";
  testing::ScratchDir dir;
  Eigen::VectorXd a = Eigen::VectorXd::LinSpaced(500, -2, 2);
  ChartOptions o;
  o.width = 500;
  o.height = 320;
  o.title = "test";
  render_line_chart_png(distribution_series({"a"}, {a}, {{200, 0, 0}}), dir / "line.png", o);
  EXPECT_GT(decoded_non_white(dir / "line.png", 500, 320), 2000);
  o.y_label = "-log10 q";
  render_bar_chart_png({"nose", "jaw", "ears"}, {5.0, 0.3, 1.0}, -std::log10(0.05), dir / "bars.png", o);
  EXPECT_GT(decoded_non_white(dir / "bars.png", 500, 320), 2000);
}

}  // namespace
}  // namespace ledvae
