// `study eigenprojections` and `study normality`.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <numeric>
#include <utility>

#include "analysis/coordinate_cache.h"
#include "analysis/csv.h"
#include "analysis/dataset.h"
#include "analysis/errors.h"
#include "analysis/files.h"
#include "analysis/local_eigenprojection.h"
#include "analysis/mesh_io.h"
#include "analysis/model_directory.h"
#include "analysis/parallel.h"
#include "analysis/progress.h"
#include "studies/normality_report.h"
#include "studies/options.h"
#include "studies/studies.h"
#include "viz/charts.h"
#include "viz/display.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

void add_common_options(po::options_description& o, const char* default_out) {
  o.add_options()
      ("out", po::value<std::string>()->default_value(default_out), "results folder (results.csv, blocks.csv, summary.json, ...)")
      ("force", po::bool_switch(), "replace --out if it exists")
      ("adjust", po::value<std::string>()->default_value("bh"), "multiplicity adjustment of the q-values: bh, by, holm or bonferroni")
      ("q", po::value<double>()->default_value(0.05), "q-value threshold of the summary counts")
      ("threads", po::value<int>()->default_value(0), "worker threads (0: all cores)");
}

void print_headline(const nlohmann::json& s, const fs::path& out) {
  const auto& c = s["columns_rejecting"];
  std::cout << s["columns"].get<long>() << " columns x " << s["rows"].get<long>() << " rows; rejecting normality at q < "
            << s["q_threshold"].get<double>() << ": Shapiro-Wilk " << c["shapiro_wilk"].get<int>() << ", Anderson-Darling "
            << c["anderson_darling"].get<int>() << ", D'Agostino-Pearson " << c["dagostino_pearson"].get<int>()
            << ", Lilliefors " << c["lilliefors"].get<int>() << "; blocks (Mardia / Henze-Zirkler): "
            << s["blocks_rejecting"]["mardia"].get<int>() << " / " << s["blocks_rejecting"]["henze_zirkler"].get<int>()
            << " of " << s["blocks_tested"].get<int>() << "\nresults: " << out.string() << "\n";
}

}  // namespace

int eigenprojection_study(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "model directory (ledvae prepare; training not needed)")
      ("data", po::value<std::string>(), "a folder of meshes to study instead of the model's own dataset")
      ("subjects", po::value<std::string>(), "a subjects CSV (subject,file) to study instead of the model's own dataset")
      ("split", po::value<std::string>()->default_value("train"), "train, val, test or all (the model's own dataset only)");
  add_common_options(o, "results/eigenprojections");
  po::variables_map vm;
  if (!parse_options("study eigenprojections", "--model MODEL_DIR [--data DIR | --subjects CSV] [--split train] [--out DIR]",
                     "For every selected local eigenprojection component (region, rank, eigenvalue index): moments, the\n"
                     "KS distance of the standardised values to N(0,1), Shapiro-Wilk, Anderson-Darling, D'Agostino-Pearson\n"
                     "and Lilliefors with q-values; per region Mardia and Henze-Zirkler. values.csv holds the standardised\n"
                     "projections themselves (one row per mesh), for figures.",
                     o, args, vm))
    return 0;
  if (vm.count("data") && vm.count("subjects")) throw UsageError("give --data or --subjects, not both");
  const fs::path model_dir = vm["model"].as<std::string>();
  const Adjustment adjustment = parse_adjustment(vm["adjust"].as<std::string>());
  const int threads = threads_option(vm);
  StagedDirectory out(vm["out"].as<std::string>(), vm["force"].as<bool>());
  const PreparedModel model = read_prepared_model(model_dir);
  const int n_vertices = static_cast<int>(model.mean.rows());

  std::vector<std::string> ids;
  std::vector<Vertices> meshes;
  std::string source, split = "all";
  if (vm.count("data") || vm.count("subjects")) {
    const Dataset d = vm.count("data") ? list_mesh_folder(vm["data"].as<std::string>()) : read_subjects_csv(vm["subjects"].as<std::string>());
    source = d.source.string();
    meshes.resize(d.entries.size());
    Progress progress("reading meshes", static_cast<long long>(d.entries.size()));
    parallel_for(static_cast<long long>(d.entries.size()), threads, [&](long long i) {
      const Mesh m = read_mesh(d.entries[static_cast<size_t>(i)].file);
      check_mesh_against_template(m, n_vertices, d.entries[static_cast<size_t>(i)].file.string());
      meshes[static_cast<size_t>(i)] = m.V;
      progress.advance();
    });
    progress.finish();
    for (const auto& e : d.entries) ids.push_back(e.subject);
  } else {
    split = vm["split"].as<std::string>();
    if (split != "train" && split != "val" && split != "test" && split != "all")
      throw UsageError("--split must be train, val, test or all, not '" + split + "'");
    const CsvTable table = read_csv(model_dir / "split.csv");
    const int subject = table.column("subject"), part = table.column("split");
    const CoordinateCache cache(model_dir / "coordinates.npy");
    source = (model_dir / "coordinates.npy").string();
    for (size_t r = 0; r < table.rows.size(); ++r)
      if (split == "all" || table.rows[r][static_cast<size_t>(part)] == split) {
        ids.push_back(table.rows[r][static_cast<size_t>(subject)]);
        meshes.push_back(cache.subject(static_cast<long long>(r)));
      }
  }
  NumericTable t;
  t.file = source;
  t.ids = ids;
  std::vector<std::vector<std::string>> leading;
  for (size_t r = 0; r < model.local_bases.size(); ++r) {
    const LocalEigenbasis& b = model.local_bases[r];
    for (Eigen::Index k = 0; k < b.basis.cols(); ++k) {
      t.columns.push_back(model.region_names[r] + "_" + std::to_string(k + 1));
      leading.push_back({model.region_names[r], std::to_string(k + 1), std::to_string(b.selected[static_cast<size_t>(k)]),
                         format_number(b.eigenvalues[k])});
    }
  }
  t.values.resize(static_cast<Eigen::Index>(meshes.size()), static_cast<Eigen::Index>(t.columns.size()));
  parallel_for(static_cast<long long>(meshes.size()), threads, [&](long long i) {
    const Eigen::VectorXd sd = signed_distances(meshes[static_cast<size_t>(i)] - model.mean, model.normals);
    Eigen::Index c = 0;
    for (const LocalEigenbasis& b : model.local_bases) {
      const Eigen::VectorXd z = project(b, sd);
      t.values.block(i, c, 1, z.size()) = z.transpose();
      c += z.size();
    }
  });
  t.blocks = blocks_from_column_names(t.columns);
  const NormalityReport report = normality_report(t, adjustment, threads);
  write_normality_tables(out.path(), t, report, {"region", "rank", "eigenvalue_index", "eigenvalue"}, leading);
  std::vector<std::vector<std::string>> value_rows;
  for (size_t i = 0; i < ids.size(); ++i) {
    std::vector<std::string> row = {ids[i]};
    for (Eigen::Index c = 0; c < t.values.cols(); ++c) row.push_back(format_number(t.values(static_cast<Eigen::Index>(i), c)));
    value_rows.push_back(row);
  }
  std::vector<std::string> value_header = {"subject"};
  value_header.insert(value_header.end(), t.columns.begin(), t.columns.end());
  write_csv_table(out.path() / "values.csv", value_header, value_rows);
  nlohmann::json figures = nlohmann::json::array();
  if (display_available()) {  // the paper's distribution figure: one panel per block (region), dashed N(0,1)
    const std::vector<Rgb> colours = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44}, {214, 39, 40}, {148, 103, 189},
                                      {140, 86, 75}, {227, 119, 194}, {127, 127, 127}};
    std::vector<ChartPanel> panels;
    for (const Block& b : t.blocks) {
      std::vector<std::string> labels;
      std::vector<Eigen::VectorXd> columns;
      for (int c : b.columns) {
        labels.push_back(t.columns[static_cast<size_t>(c)]);
        columns.push_back(t.values.col(c));
      }
      panels.push_back({b.name, distribution_series(labels, columns, colours)});
    }
    ChartOptions panel;
    panel.width = 420;
    panel.height = 300;
    panel.x_label = "standardised value";
    panel.y_label = "density";
    const int grid_columns = panels.size() <= 4 ? static_cast<int>(panels.size()) : panels.size() <= 9 ? 3 : 4;
    render_line_chart_grid_png(panels, grid_columns, out.path() / "distribution_grid.png", panel);
    figures.push_back("distribution_grid.png");
    // QQ plots of the four components that reject normality most (smallest Shapiro-Wilk p).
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
    render_line_chart_png(qq_series(labels, columns, colours), out.path() / "qq_worst.png", chart);
    figures.push_back("qq_worst.png");
  }
  nlohmann::json summary = study_provenance("eigenprojections", command_line);
  summary["figures"] = figures;
  if (!display_available()) record_figures_skipped(summary);
  summary["model"] = fs::absolute(model_dir).lexically_normal().string();
  summary["source"] = source;
  summary["split"] = split;
  summary["normality"] = normality_summary(t, report, vm["q"].as<double>());
  write_file_atomically(out.path() / "summary.json", [&](std::ostream& f) { f << write_json_text(summary); });
  out.commit();
  print_headline(summary["normality"], out.destination());
  return 0;
}

int normality_study(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  o.add_options()
      ("table", po::value<std::string>()->required(), "CSV file; a `subject` column, if present, names the rows")
      ("columns", po::value<std::string>()->default_value(""), "comma-separated columns to test (default: every numeric column)");
  add_common_options(o, "results/normality");
  po::variables_map vm;
  if (!parse_options("study normality", "--table FILE.csv [--columns a,b,c] [--out DIR]",
                     "Shapiro-Wilk, Anderson-Darling, D'Agostino-Pearson and Lilliefors per column with q-values; columns\n"
                     "named <block>_<k> also form multivariate blocks tested with Mardia and Henze-Zirkler.",
                     o, args, vm))
    return 0;
  const Adjustment adjustment = parse_adjustment(vm["adjust"].as<std::string>());
  const int threads = threads_option(vm);
  StagedDirectory out(vm["out"].as<std::string>(), vm["force"].as<bool>());
  const NumericTable t = read_numeric_table(vm["table"].as<std::string>(), split_list(vm["columns"].as<std::string>()), false);
  const NormalityReport report = normality_report(t, adjustment, threads);
  write_normality_tables(out.path(), t, report, {}, {});
  nlohmann::json summary = study_provenance("normality", command_line);
  summary["table"] = t.file;
  summary["normality"] = normality_summary(t, report, vm["q"].as<double>());
  write_file_atomically(out.path() / "summary.json", [&](std::ostream& f) { f << write_json_text(summary); });
  out.commit();
  print_headline(summary["normality"], out.destination());
  return 0;
}

}  // namespace ledvae
