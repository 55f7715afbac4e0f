#include "studies/gwas_figures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "viz/charts.h"

namespace ledvae {

void render_manhattan_png(const std::vector<ManhattanPoint>& points, double genome_wide, double suggestive, const std::string& title,
                          const std::filesystem::path& png) {
  // Chromosomes in order of appearance, each spanning its largest position, laid end to end.
  std::vector<std::string> order;
  std::map<std::string, long long> extent;
  for (const ManhattanPoint& p : points) {
    auto [it, added] = extent.emplace(p.chrom, p.pos);
    if (added) order.push_back(p.chrom);
    else it->second = std::max(it->second, p.pos);
  }
  std::map<std::string, double> offset;
  double total = 0;
  ChartOptions chart;
  for (const std::string& c : order) {
    offset[c] = total;
    const double span = std::max<double>(1.0, static_cast<double>(extent[c]));
    chart.x_ticks.emplace_back(total + span / 2, c);
    total += span * 1.02;
  }
  const Rgb colours[2] = {{31, 119, 180}, {120, 120, 120}};
  std::vector<ChartSeries> series;
  for (size_t k = 0; k < order.size(); ++k) series.push_back({order[k], {}, {}, colours[k % 2], false, true});
  std::map<std::string, size_t> index;
  for (size_t k = 0; k < order.size(); ++k) index[order[k]] = k;
  double top = 0;
  for (const ManhattanPoint& p : points) {
    ChartSeries& s = series[index[p.chrom]];
    s.x.push_back(offset[p.chrom] + static_cast<double>(p.pos));
    s.y.push_back(std::min(p.minus_log10_p, 300.0));
    top = std::max(top, std::min(p.minus_log10_p, 300.0));
  }
  for (const auto& [value, colour] : {std::pair<double, Rgb>{genome_wide, {214, 39, 40}}, {suggestive, {255, 127, 14}}})
    series.push_back({"", {0.0, std::max(total, 1.0)}, {-std::log10(value), -std::log10(value)}, colour, true, false});
  chart.title = title;
  chart.x_label = "chromosome";
  chart.y_label = "-log10 p";
  chart.width = 1100;
  chart.height = 420;
  chart.legend = false;
  render_line_chart_png(series, png, chart);
}

void render_gwas_qq_png(const std::vector<QqSeries>& series, const std::filesystem::path& png) {
  const std::vector<Rgb> colours = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44}, {214, 39, 40}, {148, 103, 189}, {140, 86, 75},
                                    {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}, {90, 130, 40}, {120, 60, 160}};  // black is the omnibus
  std::vector<ChartSeries> out;
  double top = 0;
  for (size_t k = 0; k < series.size(); ++k) {
    char label[128];
    std::snprintf(label, sizeof label, "%s (lambda %.3f)", series[k].name.c_str(), series[k].lambda_gc);
    ChartSeries s{label, {}, {}, k + 1 == series.size() ? Rgb{0, 0, 0} : colours[k % colours.size()], false, true};
    for (const auto& [expected, observed] : series[k].points) {
      s.x.push_back(expected);
      s.y.push_back(std::min(observed, 300.0));
      top = std::max(top, expected);
    }
    out.push_back(s);
  }
  out.push_back({"expected", {0.0, top}, {0.0, top}, {150, 150, 150}, true, false});
  ChartOptions chart;
  chart.title = "QQ plot of the p-values per test";
  chart.x_label = "expected -log10 p";
  chart.y_label = "observed -log10 p";
  chart.width = 700;
  chart.height = 560;
  render_line_chart_png(out, png, chart);
}

}  // namespace ledvae
