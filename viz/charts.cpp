#include "viz/charts.h"

#include <vtkAxis.h>
#include <vtkChartHistogram2D.h>
#include <vtkChartMatrix.h>
#include <vtkColorTransferFunction.h>
#include <vtkImageData.h>
#include <vtkChartXY.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkDoubleArray.h>
#include <vtkPen.h>
#include <vtkPlot.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkTable.h>
#include <vtkTextProperty.h>
#include <vtkVector.h>

#include <algorithm>
#include <boost/math/distributions/normal.hpp>
#include <cmath>

#include "analysis/core/errors.h"
#include "viz/display.h"
#include "viz/window_png.h"

namespace ledvae {

HistogramDensity histogram_density(const Eigen::VectorXd& values, int bins, double lo, double hi) {
  if (bins < 1 || !(hi > lo)) throw std::invalid_argument("histogram_density: bins >= 1 and hi > lo");
  HistogramDensity h;
  h.counts.assign(static_cast<size_t>(bins), 0);
  const double width = (hi - lo) / bins;
  long n = 0;
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) continue;
    const int b = std::clamp(static_cast<int>(std::floor((values[i] - lo) / width)), 0, bins - 1);
    ++h.counts[static_cast<size_t>(b)];
    ++n;
  }
  for (int b = 0; b < bins; ++b) {
    h.centres.push_back(lo + (b + 0.5) * width);
    h.density.push_back(n ? h.counts[static_cast<size_t>(b)] / (n * width) : 0.0);
  }
  return h;
}

std::vector<ChartSeries> distribution_series(const std::vector<std::string>& labels, const std::vector<Eigen::VectorXd>& columns,
                                             const std::vector<Rgb>& colours, int bins, double range) {
  std::vector<ChartSeries> out;
  for (size_t c = 0; c < columns.size(); ++c) {
    const HistogramDensity h = histogram_density(columns[c], bins, -range, range);
    out.push_back({labels[c], h.centres, h.density, colours[c % colours.size()], false});
  }
  ChartSeries normal{"N(0,1)", {}, {}, {0, 0, 0}, true};
  for (int k = 0; k <= 200; ++k) {
    const double x = -range + 2 * range * k / 200.0;
    normal.x.push_back(x);
    normal.y.push_back(std::exp(-0.5 * x * x) / std::sqrt(2 * M_PI));
  }
  out.push_back(normal);
  return out;
}

std::vector<ChartSeries> qq_series(const std::vector<std::string>& labels, const std::vector<Eigen::VectorXd>& columns,
                                   const std::vector<Rgb>& colours) {
  std::vector<ChartSeries> out;
  double extreme = 3;
  for (size_t c = 0; c < columns.size(); ++c) {
    std::vector<double> v;
    for (Eigen::Index i = 0; i < columns[c].size(); ++i)
      if (std::isfinite(columns[c][i])) v.push_back(columns[c][i]);
    std::sort(v.begin(), v.end());
    ChartSeries s{labels[c], {}, v, colours[c % colours.size()], false, true};
    const double n = static_cast<double>(v.size());
    for (size_t i = 0; i < v.size(); ++i) {
      s.x.push_back(boost::math::quantile(boost::math::normal(), (static_cast<double>(i) + 0.5) / n));
      extreme = std::max({extreme, std::fabs(s.x.back()), std::fabs(v[i])});
    }
    out.push_back(s);
  }
  out.push_back({"y = x", {-extreme, extreme}, {-extreme, extreme}, {0, 0, 0}, true, false});
  return out;
}

namespace {

vtkSmartPointer<vtkTable> xy_table(const std::vector<double>& x, const std::vector<double>& y, const std::string& name) {
  auto table = vtkSmartPointer<vtkTable>::New();
  auto xs = vtkSmartPointer<vtkDoubleArray>::New(), ys = vtkSmartPointer<vtkDoubleArray>::New();
  xs->SetName("x");
  ys->SetName(name.c_str());
  for (size_t i = 0; i < x.size(); ++i) {
    xs->InsertNextValue(x[i]);
    ys->InsertNextValue(y[i]);
  }
  table->AddColumn(xs);
  table->AddColumn(ys);
  return table;
}

void check_chart_size(int width, int height) {
  if (width < 64 || height < 64 || width > 8192 || height > 8192) throw UsageError("chart size must be 64..8192 pixels");
}

// An offscreen context view on its own display connection (declared first: closed last).
struct ChartCanvas {
  DisplayConnection display;
  vtkSmartPointer<vtkContextView> view = vtkSmartPointer<vtkContextView>::New();
  std::vector<vtkSmartPointer<vtkTable>> tables;  // alive until rendered

  ChartCanvas(int width, int height) {
    check_chart_size(width, height);
    view->GetRenderWindow()->SetDisplayId(display.handle());
    view->GetRenderWindow()->SetOffScreenRendering(1);
    view->GetRenderWindow()->SetSize(width, height);
    view->GetRenderWindow()->SetMultiSamples(0);
    view->GetRenderer()->SetBackground(1, 1, 1);
  }
  vtkPlot* add(vtkChart* chart, vtkIdType type, const std::vector<double>& x, const std::vector<double>& y, const std::string& name,
               const Rgb& c) {
    tables.push_back(xy_table(x, y, name));
    vtkPlot* plot = chart->AddPlot(type);
    plot->SetInputData(tables.back(), 0, 1);
    plot->SetColor(c[0], c[1], c[2], 255);
    plot->SetLabel(name);
    return plot;
  }
  void add_lines(vtkChart* chart, const std::vector<ChartSeries>& series) {
    for (const ChartSeries& s : series) {
      vtkPlot* line = add(chart, s.points ? vtkChart::POINTS : vtkChart::LINE, s.x, s.y, s.label, s.colour);
      line->SetWidth(s.points ? 1.0 : 2.0);
      if (s.dashed) line->GetPen()->SetLineType(vtkPen::DASH_LINE);
    }
  }
  void write(const std::filesystem::path& png) {
    view->GetRenderWindow()->Render();
    write_window_png(view->GetRenderWindow(), png);
  }
};

void label_chart(vtkChart* chart, const std::string& title, const std::string& x_label, const std::string& y_label) {
  chart->SetTitle(title);
  chart->GetAxis(vtkAxis::BOTTOM)->SetTitle(x_label);
  chart->GetAxis(vtkAxis::LEFT)->SetTitle(y_label);
}

}  // namespace

void render_line_chart_png(const std::vector<ChartSeries>& series, const std::filesystem::path& png, const ChartOptions& options) {
  ChartCanvas canvas(options.width, options.height);
  auto chart = vtkSmartPointer<vtkChartXY>::New();
  canvas.view->GetScene()->AddItem(chart);
  label_chart(chart, options.title, options.x_label, options.y_label);
  canvas.add_lines(chart, series);
  chart->SetShowLegend(options.legend);
  if (!options.x_ticks.empty()) {
    auto positions = vtkSmartPointer<vtkDoubleArray>::New();
    auto names = vtkSmartPointer<vtkStringArray>::New();
    for (const auto& [at, name] : options.x_ticks) {
      positions->InsertNextValue(at);
      names->InsertNextValue(name);
    }
    chart->GetAxis(vtkAxis::BOTTOM)->SetCustomTickPositions(positions, names);
  }
  canvas.write(png);
}

void render_line_chart_grid_png(const std::vector<ChartPanel>& panels, int columns, const std::filesystem::path& png,
                                const ChartOptions& panel) {
  if (panels.empty() || columns < 1) throw InputError(png.string() + ": a chart grid needs at least one panel and one column");
  const int rows = (static_cast<int>(panels.size()) + columns - 1) / columns;
  check_chart_size(panel.width, panel.height);
  ChartCanvas canvas(columns * panel.width, rows * panel.height);
  auto matrix = vtkSmartPointer<vtkChartMatrix>::New();
  canvas.view->GetScene()->AddItem(matrix);
  matrix->SetSize(vtkVector2i(columns, rows));
  matrix->SetGutter(vtkVector2f(40.0f, 64.0f));
  for (size_t i = 0; i < panels.size(); ++i) {
    const int c = static_cast<int>(i) % columns, r = rows - 1 - static_cast<int>(i) / columns;  // row 0 is the bottom
    vtkChart* chart = matrix->GetChart(vtkVector2i(c, r));
    label_chart(chart, panels[i].title, panel.x_label, panel.y_label);
    canvas.add_lines(chart, panels[i].series);
    chart->SetShowLegend(true);
  }
  canvas.write(png);
}

namespace {
void custom_ticks(vtkAxis* axis, const std::vector<std::string>& labels, double offset, bool reversed) {
  auto positions = vtkSmartPointer<vtkDoubleArray>::New();
  auto names = vtkSmartPointer<vtkStringArray>::New();
  const size_t n = labels.size();
  for (size_t i = 0; i < n; ++i) {
    positions->InsertNextValue(static_cast<double>(reversed ? n - 1 - i : i) + offset);
    names->InsertNextValue(labels[i]);
  }
  axis->SetCustomTickPositions(positions, names);
  axis->SetRange(0, static_cast<double>(n));
  axis->SetBehavior(vtkAxis::FIXED);
}
}  // namespace

void render_heat_map_png(const Eigen::MatrixXd& values, const std::vector<std::string>& row_labels,
                         const std::vector<std::string>& column_labels, const std::filesystem::path& png, const ChartOptions& options) {
  if (values.rows() != static_cast<Eigen::Index>(row_labels.size()) || values.cols() != static_cast<Eigen::Index>(column_labels.size()) ||
      values.size() == 0)
    throw InputError(png.string() + ": a heat map needs one label per row and per column");
  ChartCanvas canvas(options.width, options.height);
  auto chart = vtkSmartPointer<vtkChartHistogram2D>::New();
  canvas.view->GetScene()->AddItem(chart);
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetExtent(0, static_cast<int>(values.cols()) - 1, 0, static_cast<int>(values.rows()) - 1, 0, 0);
  image->SetOrigin(0, 0, 0);
  image->SetSpacing(1, 1, 1);
  image->AllocateScalars(VTK_DOUBLE, 1);
  for (Eigen::Index r = 0; r < values.rows(); ++r)
    for (Eigen::Index c = 0; c < values.cols(); ++c)
      *static_cast<double*>(image->GetScalarPointer(static_cast<int>(c), static_cast<int>(values.rows() - 1 - r), 0)) = values(r, c);
  chart->SetInputData(image);
  const double top = std::max(values.maxCoeff(), 1e-12);
  auto colours = vtkSmartPointer<vtkColorTransferFunction>::New();
  for (int k = 0; k <= 8; ++k) {
    const Rgb rgb = map_colour(ColourMap::Sequential, k / 8.0);
    colours->AddRGBPoint(top * k / 8.0, rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0);
  }
  chart->SetTransferFunction(colours);
  chart->SetTitle(options.title);
  chart->GetAxis(vtkAxis::BOTTOM)->SetTitle(options.x_label);
  chart->GetAxis(vtkAxis::LEFT)->SetTitle(options.y_label);
  custom_ticks(chart->GetAxis(vtkAxis::BOTTOM), column_labels, 0.5, false);
  custom_ticks(chart->GetAxis(vtkAxis::LEFT), row_labels, 0.5, true);
  chart->GetAxis(vtkAxis::BOTTOM)->GetLabelProperties()->SetOrientation(90);
  chart->GetAxis(vtkAxis::BOTTOM)->GetLabelProperties()->SetJustificationToRight();
  canvas.write(png);
}

void render_bar_chart_png(const std::vector<std::string>& labels, const std::vector<double>& values, double threshold,
                          const std::filesystem::path& png, const ChartOptions& options) {
  ChartCanvas canvas(options.width, options.height);
  auto chart = vtkSmartPointer<vtkChartXY>::New();
  canvas.view->GetScene()->AddItem(chart);
  label_chart(chart, options.title, options.x_label, options.y_label);
  std::vector<double> x(values.size());
  for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<double>(i);
  canvas.add(chart, vtkChart::BAR, x, values, options.y_label, {70, 110, 180});
  if (threshold > 0) {
    vtkPlot* line = canvas.add(chart, vtkChart::LINE, {-0.5, values.size() - 0.5}, {threshold, threshold}, "threshold", {200, 30, 30});
    line->GetPen()->SetLineType(vtkPen::DASH_LINE);
    line->SetWidth(2.0);
  }
  auto positions = vtkSmartPointer<vtkDoubleArray>::New();
  auto names = vtkSmartPointer<vtkStringArray>::New();
  for (size_t i = 0; i < labels.size(); ++i) {
    positions->InsertNextValue(static_cast<double>(i));
    names->InsertNextValue(labels[i]);
  }
  vtkAxis* bottom = chart->GetAxis(vtkAxis::BOTTOM);
  bottom->SetCustomTickPositions(positions, names);
  bottom->GetLabelProperties()->SetOrientation(90);
  bottom->GetLabelProperties()->SetJustificationToRight();
  bottom->SetRange(-0.5, values.size() - 0.5);
  bottom->SetBehavior(vtkAxis::FIXED);
  canvas.write(png);
}

}  // namespace ledvae
