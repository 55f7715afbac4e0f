// `study eigenprojections` and `study normality`.
#include "studies/normality_studies.h"

#include "analysis/shape/eigenprojection_codes.h"

#include <algorithm>
#include <cstdio>
#include <functional>
#include <numeric>
#include <optional>
#include <utility>

#include "analysis/core/errors.h"
#include "analysis/core/parallel.h"
#include "analysis/io/mesh_io.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/dataset.h"
#include "analysis/shape/local_eigenprojection.h"
#include "analysis/shape/model_directory.h"
#include "viz/charts.h"

namespace ledvae {

namespace fs = std::filesystem;

void to_json(nlohmann::json& j, const NormalitySummary& s) {
  j = s.header;
  if (s.header.study == StudyKind::Eigenprojections) {
    j["model"] = s.model;
    j["source"] = s.source;
    j["split"] = s.split;
  } else {
    j.erase("figures");  // study normality draws none and never wrote the key
    j["table"] = s.table;
  }
  j["normality"] = s.normality;
}

void from_json(const nlohmann::json& j, NormalitySummary& s) {
  s = NormalitySummary();
  s.header = j.get<StudyHeader>();
  if (s.header.study == StudyKind::Eigenprojections) {
    s.model = j.at("model").get<std::string>();
    s.source = j.at("source").get<std::string>();
    s.split = j.at("split").get<std::string>();
  } else {
    s.table = j.at("table").get<std::string>();
  }
  s.normality = j.at("normality").get<NormalityCounts>();
}

namespace {

// The meshes studied by `study eigenprojections`, with their ids and where they came from.
struct MeshSample {
  std::vector<std::string> ids;
  std::vector<Vertices> meshes;
  std::string source, split = "all";
};

MeshSample read_dataset_meshes(const Dataset& d, int n_vertices, int threads, const Progress& progress) {
  MeshSample s;
  s.source = d.source.string();
  s.meshes.resize(d.entries.size());
  std::optional<ProgressBar> bar;
  if (progress.printing()) bar.emplace("reading meshes", static_cast<long long>(d.entries.size()));
  parallel_for(static_cast<long long>(d.entries.size()), threads, [&](long long i) {
    const DatasetEntry& e = d.entries[static_cast<size_t>(i)];
    const Mesh m = read_mesh(e.file);
    check_mesh_against_template(m, n_vertices, e.file.string());
    s.meshes[static_cast<size_t>(i)] = m.V;
    if (bar) bar->advance();
  });
  if (bar) bar->finish();
  for (const auto& e : d.entries) s.ids.push_back(e.subject);
  return s;
}

MeshSample read_model_meshes(const ModelDirectory& dir, const std::string& split) {
  MeshSample s;
  const SplitSubjects part = dir.split(split);
  const CoordinateCache cache(dir.coordinates_file());
  s.source = dir.coordinates_file().string();
  s.split = split;
  s.ids = part.names;
  for (long long row : part.cache_rows) s.meshes.push_back(cache.subject(row));
  return s;
}

MeshSample read_meshes(const EigenprojectionOptions& o, int n_vertices, int threads, const Progress& progress) {
  if (!o.data.empty()) return read_dataset_meshes(list_mesh_folder(o.data), n_vertices, threads, progress);
  if (!o.subjects.empty()) return read_dataset_meshes(read_subjects_csv(o.subjects), n_vertices, threads, progress);
  return read_model_meshes(o.model_dir, o.split);
}

// One column per local eigenprojection component, named <region>_<rank>: the standardised projections
// of every mesh's displacement field (the model's signed distance) from the mean, along the template normals.
NumericTable eigenprojection_table(const PreparedModel& model, const MeshSample& sample, int threads) {
  NumericTable t;
  t.file = sample.source;
  t.ids = sample.ids;
  for (size_t r = 0; r < model.local_bases.size(); ++r)
    for (Eigen::Index k = 0; k < model.local_bases[r].basis.cols(); ++k)
      t.columns.push_back(model.region_names[r] + "_" + std::to_string(k + 1));
  t.values = eigenprojection_codes(model, sample.meshes, threads);
  t.blocks = blocks_from_column_names(t.columns);
  return t;
}

// results.csv's leading columns: region, rank, the eigenvalue index selected and its eigenvalue.
LeadingColumns component_columns(const PreparedModel& model) {
  LeadingColumns l;
  l.header = {"region", "rank", "eigenvalue_index", "eigenvalue"};
  for (size_t r = 0; r < model.local_bases.size(); ++r) {
    const LocalEigenbasis& b = model.local_bases[r];
    for (Eigen::Index k = 0; k < b.basis.cols(); ++k)
      l.cells.push_back({model.region_names[r], std::to_string(k + 1), std::to_string(b.selected[static_cast<size_t>(k)]),
                         format_number(b.eigenvalues[k])});
  }
  return l;
}

void write_values(const StudyOutput& out, const NumericTable& t) {
  std::vector<std::vector<std::string>> rows;
  for (size_t i = 0; i < t.ids.size(); ++i) {
    std::vector<std::string> row = {t.ids[i]};
    for (Eigen::Index c = 0; c < t.values.cols(); ++c) row.push_back(format_number(t.values(static_cast<Eigen::Index>(i), c)));
    rows.push_back(row);
  }
  std::vector<std::string> header = {"subject"};
  header.insert(header.end(), t.columns.begin(), t.columns.end());
  out.write_csv("values.csv", header, rows);
}

const std::vector<Rgb>& series_colours() {
  static const std::vector<Rgb> colours = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44},  {214, 39, 40},
                                           {148, 103, 189}, {140, 86, 75}, {227, 119, 194}, {127, 127, 127}};
  return colours;
}

// The paper's distribution figure: one panel per block (region), the densities of its components
// against the dashed N(0,1).
void render_distribution_grid(StudyOutput& out, const NumericTable& t) {
  std::vector<ChartPanel> panels;
  for (const Block& b : t.blocks) {
    std::vector<std::string> labels;
    std::vector<Eigen::VectorXd> columns;
    for (int c : b.columns) {
      labels.push_back(t.columns[static_cast<size_t>(c)]);
      columns.push_back(t.values.col(c));
    }
    panels.push_back({b.name, distribution_series(labels, columns, series_colours())});
  }
  ChartOptions panel;
  panel.width = 420;
  panel.height = 300;
  panel.x_label = "standardised value";
  panel.y_label = "density";
  const int grid_columns = panels.size() <= 4 ? static_cast<int>(panels.size()) : panels.size() <= 9 ? 3 : 4;
  render_line_chart_grid_png(panels, grid_columns, out.folder() / "distribution_grid.png", panel);
  out.add_figure("distribution_grid.png");
}

// Normal QQ plots of the four components that reject normality most (smallest Shapiro-Wilk p).
void render_qq_worst(StudyOutput& out, const NumericTable& t, const NormalityReport& report) {
  std::vector<size_t> order(report.columns.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return std::make_pair(report.columns[a].shapiro.p_value, a) < std::make_pair(report.columns[b].shapiro.p_value, b);
  });
  std::vector<std::string> labels;
  std::vector<Eigen::VectorXd> columns;
  for (size_t k = 0; k < order.size() && k < 4; ++k) {
    char q[32];
    std::snprintf(q, sizeof q, " (SW q %.3g)", report.columns[order[k]].q_shapiro);
    labels.push_back(t.columns[order[k]] + q);
    columns.push_back(t.values.col(static_cast<Eigen::Index>(order[k])));
  }
  ChartOptions chart;
  chart.title = "normal QQ plots of the most non-normal components";
  chart.x_label = "N(0,1) quantile";
  chart.y_label = "standardised value";
  render_line_chart_png(qq_series(labels, columns, series_colours()), out.folder() / "qq_worst.png", chart);
  out.add_figure("qq_worst.png");
}

// What both studies do with their table: test it, write results.csv and blocks.csv, then the study's
// own outputs (`extra`, may be empty), and commit summary.json with the header and counts filled in.
using ExtraOutputs = std::function<void(StudyOutput&, const NormalityReport&)>;
NormalityStudyResult test_and_commit(StudyOutput& out, const NumericTable& t, const NormalityTestOptions& o, int threads,
                                     const LeadingColumns& leading, NormalitySummary summary, const ExtraOutputs& extra) {
  NormalityStudyResult result;
  result.report = normality_report(t, o.adjustment, threads);
  write_normality_tables(out, t, result.report, leading);
  if (extra) extra(out, result.report);
  summary.header = out.header();
  summary.normality = normality_counts(t, result.report, o.q);
  out.commit(summary);
  result.folder = out.destination();
  result.summary = std::move(summary);
  return result;
}

void check_eigenprojection_options(const EigenprojectionOptions& o) {
  if (!o.data.empty() && !o.subjects.empty()) throw UsageError("give --data or --subjects, not both");
  if (o.model_dir.empty()) throw UsageError("--model is required");
  const bool own_dataset = o.data.empty() && o.subjects.empty();  // --split is ignored otherwise
  if (own_dataset && o.split != "train" && o.split != "val" && o.split != "test" && o.split != "all")
    throw UsageError("--split must be train, val, test or all, not '" + o.split + "'");
}

}  // namespace

NormalityStudyResult run_eigenprojection_study(const EigenprojectionOptions& o, const Progress& progress) {
  check_eigenprojection_options(o);
  const int threads = resolve_threads(o.threads);
  StudyOutput out(o.out, o.force, StudyKind::Eigenprojections, o.command_line);
  const PreparedModel model = read_prepared_model(o.model_dir);
  const MeshSample sample = read_meshes(o, static_cast<int>(model.mean.rows()), threads, progress);
  const NumericTable t = eigenprojection_table(model, sample, threads);
  NormalitySummary summary;
  summary.model = fs::absolute(o.model_dir).lexically_normal().string();
  summary.source = sample.source;
  summary.split = sample.split;
  return test_and_commit(out, t, o, threads, component_columns(model), summary,
                         [&](StudyOutput& folder, const NormalityReport& report) {
                           write_values(folder, t);
                           if (!folder.figures_possible()) return;
                           render_distribution_grid(folder, t);
                           render_qq_worst(folder, t, report);
                         });
}

NormalityStudyResult run_normality_study(const NormalityOptions& o) {
  const int threads = resolve_threads(o.threads);
  StudyOutput out(o.out, o.force, StudyKind::Normality, o.command_line);
  const NumericTable t = read_numeric_table(o.table, o.columns, false);
  out.set_code_kind(t.code_kind);
  NormalitySummary summary;
  summary.table = t.file;
  return test_and_commit(out, t, o, threads, {}, summary, nullptr);
}

}  // namespace ledvae
