// Charts rendered offscreen with vtkChartXY: line charts (histogram densities against the N(0,1)
// density, the paper's eigenprojection-distribution figure) and bar charts (-log10 q per region with
// the threshold line). The plotted data are plain value types, so tests check them without pixels.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "viz/colour_maps.h"

namespace ledvae {

// `bins` equal bins over [lo, hi]; values outside are counted in the end bins; density = count / (n w).
struct HistogramDensity {
  std::vector<double> centres, density;
  std::vector<long> counts;
};
HistogramDensity histogram_density(const Eigen::VectorXd& values, int bins, double lo, double hi);

struct ChartSeries {
  std::string label;
  std::vector<double> x, y;
  Rgb colour{0, 0, 0};
  bool dashed = false;
  bool points = false;  // markers instead of a line
};

struct ChartOptions {
  int width = 640, height = 420;
  std::string title, x_label, y_label;
  bool legend = true;
  // Labelled ticks on the x axis instead of numbers (e.g. chromosomes at their midpoints); empty: numbers.
  std::vector<std::pair<double, std::string>> x_ticks;
};

// One series per column (its histogram density over [-range, range]) and last the N(0,1) density, dashed.
std::vector<ChartSeries> distribution_series(const std::vector<std::string>& labels, const std::vector<Eigen::VectorXd>& columns,
                                             const std::vector<Rgb>& colours, int bins = 24, double range = 4.0);

// Normal QQ plot: per column, sorted values against Phi^-1((i - 0.5) / n), as markers; last the dashed y = x.
std::vector<ChartSeries> qq_series(const std::vector<std::string>& labels, const std::vector<Eigen::VectorXd>& columns,
                                   const std::vector<Rgb>& colours);

void render_line_chart_png(const std::vector<ChartSeries>& series, const std::filesystem::path& png, const ChartOptions& options);
// Panels in a grid of `columns` (filled row by row from the top), each panel.width x panel.height with its
// own title and legend; the axis labels of `panel` on every chart.
struct ChartPanel {
  std::string title;
  std::vector<ChartSeries> series;
};
void render_line_chart_grid_png(const std::vector<ChartPanel>& panels, int columns, const std::filesystem::path& png,
                                const ChartOptions& panel);
// A heat map of values (rows x columns, row 0 at the top), sequential colours from 0 to the largest value,
// with a colour legend; labels on the axes. InputError when the labels do not match the values' shape.
void render_heat_map_png(const Eigen::MatrixXd& values, const std::vector<std::string>& row_labels,
                         const std::vector<std::string>& column_labels, const std::filesystem::path& png, const ChartOptions& options);
// Bars (one per label) and a dashed horizontal line at `threshold` (not drawn when <= 0).
void render_bar_chart_png(const std::vector<std::string>& labels, const std::vector<double>& values, double threshold,
                          const std::filesystem::path& png, const ChartOptions& options);

}  // namespace ledvae
