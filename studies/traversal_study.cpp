// `study traversals`: the paper's qualitative disentanglement check made into numbers. For every latent
// i, G(+r e_i) and G(-r e_i) from the zero code; the per-vertex distance between the two; the latents x
// regions matrix of its mean over each region's vertices; and the share of a latent's total (sum over
// regions of the mean distances) that falls in the region owning its latent slice.
#include <Eigen/Cholesky>
#include <cstdio>
#include <iostream>

#include "analysis/errors.h"
#include "analysis/files.h"
#include "analysis/model_directory.h"
#include "analysis/npy.h"
#include "encoder/runtime.h"
#include "encoder/trained_model.h"
#include "studies/options.h"
#include "studies/studies.h"
#include "studies/study_data.h"
#include "studies/true_factors.h"
#include "viz/charts.h"
#include "viz/display.h"
#include "viz/render.h"

namespace ledvae {

namespace fs = std::filesystem;

int traversal_study(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "trained model directory")
      ("range", po::value<double>()->default_value(3.0), "traverse each latent from -range to +range (in code units)")
      ("out", po::value<std::string>()->default_value("results/traversals"), "results folder")
      ("factors", po::value<std::string>()->default_value(""),
       "factors.csv of the population the model was trained on (ledvae synth): also report which true factors each latent moves")
      ("figure-size", po::value<int>()->default_value(220), "pixel size of one render in the per-region grids")
      ("force", po::bool_switch(), "replace --out if it exists")
      ("threads", po::value<int>()->default_value(0), "LibTorch threads (0: all cores)")
      ("device", po::value<std::string>()->default_value("cpu"), "cpu or cuda");
  po::variables_map vm;
  if (!parse_options("study traversals", "--model MODEL_DIR [--range 3] [--factors factors.csv] [--out DIR]",
                     "For each latent: the per-vertex distance between G(+range e_i) and G(-range e_i), its mean over\n"
                     "every region (matrix.csv), and the share of that displacement inside the latent's own region\n"
                     "(results.csv; summary.json holds the mean share). distances.npy (latents x vertices, float32)\n"
                     "holds the fields for heat maps. With --factors, the traversal displacement is regressed on the\n"
                     "true factors' displacement fields (fitted on the model's training meshes): factor_moves.csv\n"
                     "gives each factor's change from -range to +range, results.csv the factor that moves most and\n"
                     "the share of the movement (sum of squares) in the latent's own region's factors. With an X\n"
                     "display: traversal_<region>.png (G(-range e_i), G(+range e_i) and the distance map per latent)\n"
                     "and traversal_distances.png (the paper's traversal plot).",
                     o, args, vm))
    return 0;
  const double range = vm["range"].as<double>();
  if (!(range > 0)) throw UsageError("--range must be positive");
  StagedDirectory out(vm["out"].as<std::string>(), vm["force"].as<bool>());
  configure_torch({vm["device"].as<std::string>(), threads_option(vm)});
  const fs::path model_dir = vm["model"].as<std::string>();
  const auto model = TrainedModel::load(model_dir, vm["device"].as<std::string>());
  const int latents = model->latent_size(), kappa = model->kappa();
  const auto& regions = model->region_names();
  const auto& members = model->region_vertices();
  const int figure_size = vm["figure-size"].as<int>();
  if (figure_size < 64 || figure_size > 2000) throw UsageError("--figure-size must be between 64 and 2000 pixels");
  const fs::path factors_csv = vm["factors"].as<std::string>();
  Eigen::MatrixXd codes = Eigen::MatrixXd::Zero(2 * latents + 1, latents);  // the last row: the zero code
  for (int i = 0; i < latents; ++i) {
    codes(2 * i, i) = range;
    codes(2 * i + 1, i) = -range;
  }
  const std::vector<Vertices> shapes = model->generate(codes);
  const int n = model->template_mesh().vertex_count();
  TrueFactors truth;
  Eigen::MatrixXd factor_fields;  // (3N) x factors
  if (!factors_csv.empty()) {
    const SplitSubjects train = model_split(model_dir, "train");
    truth = read_true_factors(factors_csv, train.names);
    factor_fields = factor_displacement_fields(model_dir, train, truth);
  }
  Eigen::LDLT<Eigen::MatrixXd> factor_solver;
  if (factor_fields.size()) factor_solver.compute(factor_fields.transpose() * factor_fields);
  Eigen::MatrixXd factor_moves(latents, factor_fields.cols());
  std::vector<std::vector<std::string>> factor_rows;
  double factor_share_sum = 0;
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> distances(latents, n);
  Eigen::MatrixXd matrix(latents, static_cast<Eigen::Index>(regions.size()));
  std::vector<std::vector<std::string>> rows, matrix_rows;
  double share_sum = 0;
  std::vector<double> region_share(regions.size(), 0.0);
  for (int i = 0; i < latents; ++i) {
    const Eigen::VectorXd d = (shapes[static_cast<size_t>(2 * i)] - shapes[static_cast<size_t>(2 * i + 1)]).rowwise().norm();
    distances.row(i) = d.transpose().cast<float>();
    for (size_t r = 0; r < regions.size(); ++r) {
      double sum = 0;
      for (int v : members[r]) sum += d[v];
      matrix(i, static_cast<Eigen::Index>(r)) = members[r].empty() ? 0.0 : sum / static_cast<double>(members[r].size());
    }
    const int own = i / kappa;
    const double total = matrix.row(i).sum();
    const double share = total > 0 ? matrix(i, own) / total : 0.0;
    Eigen::Index top = 0;
    matrix.row(i).maxCoeff(&top);
    share_sum += share;
    region_share[static_cast<size_t>(own)] += share / kappa;
    const std::string name = regions[static_cast<size_t>(own)] + "_" + std::to_string(i % kappa + 1);
    std::vector<std::string> row = {name, regions[static_cast<size_t>(own)], format_number(matrix(i, own)), format_number(total),
                                    format_number(share), regions[static_cast<size_t>(top)], format_number(d.maxCoeff())};
    if (factor_fields.size()) {
      const Vertices delta = shapes[static_cast<size_t>(2 * i)] - shapes[static_cast<size_t>(2 * i + 1)];
      const Eigen::Map<const Eigen::VectorXd> flat(delta.data(), 3 * static_cast<Eigen::Index>(n));  // row-major: xyz interleaved
      const Eigen::VectorXd beta = factor_solver.solve(factor_fields.transpose() * flat);
      factor_moves.row(i) = beta.transpose();
      Eigen::Index top_factor = 0;
      beta.cwiseAbs().maxCoeff(&top_factor);
      double own_energy = 0;
      for (Eigen::Index c = 0; c < beta.size(); ++c)
        if (truth.names[static_cast<size_t>(c)].rfind(regions[static_cast<size_t>(own)] + "_", 0) == 0) own_energy += beta[c] * beta[c];
      const double energy = beta.squaredNorm();
      const double own_share = energy > 0 ? own_energy / energy : 0.0;
      factor_share_sum += own_share;
      row.push_back(truth.names[static_cast<size_t>(top_factor)]);
      row.push_back(format_number(beta[top_factor]));
      row.push_back(format_number(energy > 0 ? beta[top_factor] * beta[top_factor] / energy : 0.0));
      row.push_back(format_number(own_share));
      std::vector<std::string> f = {name};
      for (Eigen::Index c = 0; c < beta.size(); ++c) f.push_back(format_number(beta[c]));
      factor_rows.push_back(f);
    }
    rows.push_back(row);
    std::vector<std::string> m = {name};
    for (Eigen::Index r = 0; r < matrix.cols(); ++r) m.push_back(format_number(matrix(i, r)));
    matrix_rows.push_back(m);
  }
  std::vector<std::string> result_header = {"latent", "region", "own_region_mean_distance", "sum_of_region_means", "in_region_share",
                                            "most_moved_region", "max_distance"};
  if (factor_fields.size()) {
    for (const char* c : {"most_moved_factor", "its_change", "its_share", "own_region_factor_share"}) result_header.push_back(c);
    std::vector<std::string> factor_header = {"latent"};
    factor_header.insert(factor_header.end(), truth.names.begin(), truth.names.end());
    write_csv_table(out.path() / "factor_moves.csv", factor_header, factor_rows);
  }
  write_csv_table(out.path() / "results.csv", result_header, rows);
  std::vector<std::string> header = {"latent"};
  header.insert(header.end(), regions.begin(), regions.end());
  write_csv_table(out.path() / "matrix.csv", header, matrix_rows);
  const bool figures = display_available();
  if (figures) {  // per region: G(-r e_i), G(+r e_i) in region colours and the distance map, one row per latent
    const Mesh& t = model->template_mesh();
    Mesh framing = t;
    framing.V = shapes.back();
    GridOptions grid;
    grid.cell_width = grid.cell_height = figure_size;
    char range_text[32];
    std::snprintf(range_text, sizeof range_text, "%g", range);
    grid.column_labels = {std::string("G(-") + range_text + " e_i)", std::string("G(+") + range_text + " e_i)", "distance"};
    for (size_t r = 0; r < regions.size(); ++r) {
      std::vector<std::vector<GridCell>> cells;
      grid.row_labels.clear();
      const double region_max = distances.middleRows(static_cast<Eigen::Index>(r) * kappa, kappa).maxCoeff();  // one scale per figure
      for (int k = 0; k < kappa; ++k) {
        const int i = static_cast<int>(r) * kappa + k;
        ScalarField field;
        field.values = distances.row(i).transpose().cast<double>();
        field.max = region_max;
        field.title = "distance";
        cells.push_back({{shapes[static_cast<size_t>(2 * i + 1)], t.C, std::nullopt, ""},
                         {shapes[static_cast<size_t>(2 * i)], t.C, std::nullopt, ""},
                         {shapes.back(), Colours(), field, ""}});
        grid.row_labels.push_back(regions[r] + "_" + std::to_string(k + 1));
      }
      grid.title = "traversals of the " + regions[r] + " latents";
      render_grid_png(framing, cells, out.path() / ("traversal_" + regions[r] + ".png"), grid);
    }
  }
  if (figures) {  // the paper's traversal plot: per region, mean distance against the latent index
    const std::vector<Rgb> colours = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44}, {214, 39, 40}, {148, 103, 189}, {140, 86, 75},
                                      {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}, {0, 0, 0}, {120, 60, 160}};
    std::vector<ChartSeries> series;
    for (size_t r = 0; r < regions.size(); ++r) {
      ChartSeries s{regions[r], {}, {}, colours[r % colours.size()], r >= colours.size(), false};
      for (int i = 0; i < latents; ++i) {
        s.x.push_back(i + 1);
        s.y.push_back(matrix(i, static_cast<Eigen::Index>(r)));
      }
      series.push_back(s);
    }
    ChartOptions chart;
    chart.title = "mean distance between G(+r e_i) and G(-r e_i) per region";
    chart.x_label = "latent i (kappa per region, in region order)";
    chart.y_label = "mean distance";
    chart.width = 900;
    render_line_chart_png(series, out.path() / "traversal_distances.png", chart);
  }
  write_npy(out.path() / "distances.npy", distances.data(), {static_cast<std::int64_t>(latents), static_cast<std::int64_t>(n)});
  nlohmann::json summary = study_provenance("traversals", command_line);
  summary["model"] = fs::absolute(model_dir).lexically_normal().string();
  const nlohmann::json manifest = read_model_manifest(model_dir);
  if (manifest.contains("training") && manifest["training"].contains("arch")) summary["arch"] = manifest["training"]["arch"];
  summary["range"] = range;
  summary["latents"] = latents;
  summary["chance_share"] = 1.0 / static_cast<double>(regions.size());
  summary["mean_in_region_share"] = share_sum / latents;
  if (factor_fields.size()) {
    summary["factors"] = fs::absolute(factors_csv).lexically_normal().string();
    summary["mean_own_region_factor_share"] = factor_share_sum / latents;
  }
  if (!figures) record_figures_skipped(summary);
  summary["in_region_share_by_region"] = nlohmann::json::object();
  for (size_t r = 0; r < regions.size(); ++r) summary["in_region_share_by_region"][regions[r]] = region_share[r];
  write_file_atomically(out.path() / "summary.json", [&](std::ostream& f) { f << write_json_text(summary); });
  out.commit();
  std::printf("%d latents traversed over +-%g: mean in-region share of the displacement %.3f (chance %.3f)\n", latents, range,
              share_sum / latents, 1.0 / static_cast<double>(regions.size()));
  for (size_t r = 0; r < regions.size(); ++r) std::printf("  %-14s %.3f\n", regions[r].c_str(), region_share[r]);
  if (factor_fields.size())
    std::printf("true factors: mean share of each latent's factor movement in its own region's factors %.3f\n", factor_share_sum / latents);
  std::cout << "results: " << out.destination().string() << "\n";
  return 0;
}

}  // namespace ledvae
