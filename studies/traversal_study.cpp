#include "studies/traversal_study.h"

#include "analysis/shape/regions.h"

#include <Eigen/Cholesky>
#include <cstdint>
#include <cstdio>

#include "analysis/core/errors.h"
#include "analysis/io/npy.h"
#include "analysis/shape/model_directory.h"
#include "encoder/trained_model.h"
#include "studies/study_data.h"
#include "studies/json_fields.h"
#include "viz/charts.h"
#include "viz/render.h"
#include "workflows/true_factors.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

// The keys every summary has; the others were added later (read with their defaults) or are optional.
template <class F> void fields(TraversalSummary& s, const F& f) {
  f("model", s.model), f("range", s.range), f("latents", s.latents), f("chance_share", s.chance_share),
      f("mean_in_region_share", s.mean_in_region_share), f("in_region_share_by_region", s.in_region_share_by_region);
}

}  // namespace

void to_json(nlohmann::json& j, const TraversalSummary& s) {
  j = s.header;
  fields(for_writing(s), JsonWriter{j});
  if (!s.arch.empty()) j["arch"] = s.arch;
  j["unit"] = s.unit;
  j["mm_per_unit"] = s.mm_per_unit;
  j["mean_own_region_distance"] = s.mean_own_region_distance;
  if (!s.factors.empty()) j["factors"] = s.factors;
  if (s.mean_own_region_factor_share) j["mean_own_region_factor_share"] = *s.mean_own_region_factor_share;
}

void from_json(const nlohmann::json& j, TraversalSummary& s) {
  s = TraversalSummary();
  s.header = j.get<StudyHeader>();
  fields(s, JsonReader{j});
  s.arch = j.value("arch", "");
  s.unit = j.value("unit", "units");
  s.mm_per_unit = j.value("mm_per_unit", 1.0);
  s.mean_own_region_distance = j.value("mean_own_region_distance", 0.0);
  s.factors = j.value("factors", "");
  if (j.contains("mean_own_region_factor_share")) s.mean_own_region_factor_share = j["mean_own_region_factor_share"].get<double>();
}

namespace {

void check_options(const TraversalOptions& o) {
  if (!(o.range > 0)) throw UsageError("--range must be positive");
  if (o.figure_size < 64 || o.figure_size > 2000) throw UsageError("--figure-size must be between 64 and 2000 pixels");
}

// G(+range e_i) at 2i, G(-range e_i) at 2i + 1, and last the zero code's shape.
std::vector<Vertices> traversal_shapes(const TrainedModel& model, double range) {
  const int latents = model.latent_size();
  Eigen::MatrixXd codes = Eigen::MatrixXd::Zero(2 * latents + 1, latents);
  for (int i = 0; i < latents; ++i) {
    codes(2 * i, i) = range;
    codes(2 * i + 1, i) = -range;
  }
  return model.generate(codes);
}

// The true factors' displacement fields on the training split and the normal equations of the
// least-squares regression of a displacement on them; empty without factors.
struct FactorFit {
  TrueFactors truth;
  Eigen::MatrixXd fields;  // (3N) x factors, interleaved xyz
  Eigen::LDLT<Eigen::MatrixXd> solver;
  bool active() const { return fields.size() > 0; }
};

FactorFit fit_factors(const TraversalOptions& o) {
  FactorFit fit;
  if (o.factors.empty()) return fit;
  const ModelDirectory dir(o.model_dir);
  const SplitSubjects train = dir.split("train");
  fit.truth = read_true_factors(o.factors, train.names);
  fit.fields = factor_displacement_fields(dir, train, fit.truth);
  if (fit.active()) fit.solver.compute(fit.fields.transpose() * fit.fields);
  return fit;
}

LatentFactorMove factor_move(const FactorFit& fit, const Vertices& delta, const std::string& own_region) {
  const Eigen::Map<const Eigen::VectorXd> flat(delta.data(), 3 * delta.rows());  // row-major: xyz interleaved
  LatentFactorMove m;
  m.change = fit.solver.solve(fit.fields.transpose() * flat);
  Eigen::Index top = 0;
  m.change.cwiseAbs().maxCoeff(&top);
  double own_energy = 0;
  for (Eigen::Index c = 0; c < m.change.size(); ++c)
    if (fit.truth.names[static_cast<size_t>(c)].rfind(own_region + "_", 0) == 0) own_energy += m.change[c] * m.change[c];
  const double energy = m.change.squaredNorm();
  m.most_moved_factor = fit.truth.names[static_cast<size_t>(top)];
  m.its_change = m.change[top];
  m.its_share = energy > 0 ? m.change[top] * m.change[top] / energy : 0.0;
  m.own_region_factor_share = energy > 0 ? own_energy / energy : 0.0;
  return m;
}

// The mean of a per-vertex distance over each region's vertices (0 for an empty region).
LatentTraversal describe_latent(int i, int kappa, const std::vector<std::string>& regions, const Eigen::RowVectorXd& means,
                                double max_distance) {
  const int own = i / kappa;
  LatentTraversal t;
  t.region = regions[static_cast<size_t>(own)];
  t.latent = t.region + "_" + std::to_string(i % kappa + 1);
  t.own_region_mean_distance = means[own];
  t.sum_of_region_means = means.sum();
  t.in_region_share = t.sum_of_region_means > 0 ? means[own] / t.sum_of_region_means : 0.0;
  Eigen::Index top = 0;
  means.maxCoeff(&top);
  t.most_moved_region = regions[static_cast<size_t>(top)];
  t.max_distance = max_distance;
  return t;
}

// Fills the result's distances, matrix and per-latent rows.
void traverse_latents(const TrainedModel& model, const std::vector<Vertices>& shapes, const FactorFit& fit, double mm_per_unit,
                      TraversalResult& r) {
  const int latents = model.latent_size();
  r.regions = model.region_names();
  r.distances.resize(latents, model.template_mesh().vertex_count());
  r.matrix.resize(latents, static_cast<Eigen::Index>(r.regions.size()));
  if (fit.active()) r.factor_names = fit.truth.names;
  for (int i = 0; i < latents; ++i) {
    const Vertices delta = shapes[static_cast<size_t>(2 * i)] - shapes[static_cast<size_t>(2 * i + 1)];
    const Eigen::VectorXd d = delta.rowwise().norm() * mm_per_unit;
    r.distances.row(i) = d.transpose().cast<float>();
    r.matrix.row(i) = region_means(d, model.region_vertices());
    LatentTraversal t = describe_latent(i, model.kappa(), r.regions, r.matrix.row(i), d.maxCoeff());
    if (fit.active()) t.factors = factor_move(fit, delta, t.region);
    r.latents.push_back(t);
  }
}

// results.csv, matrix.csv and (with factors) factor_moves.csv.
void write_tables(const StudyOutput& out, const TraversalResult& r) {
  std::vector<std::vector<std::string>> rows, matrix_rows, factor_rows;
  for (size_t i = 0; i < r.latents.size(); ++i) {
    const LatentTraversal& t = r.latents[i];
    std::vector<std::string> row = {t.latent, t.region, format_number(t.own_region_mean_distance), format_number(t.sum_of_region_means),
                                    format_number(t.in_region_share), t.most_moved_region, format_number(t.max_distance)};
    if (t.factors) {
      const LatentFactorMove& m = *t.factors;
      for (const std::string& cell : {m.most_moved_factor, format_number(m.its_change), format_number(m.its_share),
                                      format_number(m.own_region_factor_share)})
        row.push_back(cell);
      std::vector<std::string> f = {t.latent};
      for (Eigen::Index c = 0; c < m.change.size(); ++c) f.push_back(format_number(m.change[c]));
      factor_rows.push_back(f);
    }
    rows.push_back(row);
    std::vector<std::string> m = {t.latent};
    for (Eigen::Index c = 0; c < r.matrix.cols(); ++c) m.push_back(format_number(r.matrix(static_cast<Eigen::Index>(i), c)));
    matrix_rows.push_back(m);
  }
  std::vector<std::string> result_header = {"latent", "region", "own_region_mean_distance", "sum_of_region_means", "in_region_share",
                                            "most_moved_region", "max_distance"};
  if (!r.factor_names.empty()) {
    for (const char* c : {"most_moved_factor", "its_change", "its_share", "own_region_factor_share"}) result_header.push_back(c);
    std::vector<std::string> factor_header = {"latent"};
    factor_header.insert(factor_header.end(), r.factor_names.begin(), r.factor_names.end());
    out.write_csv("factor_moves.csv", factor_header, factor_rows);
  }
  out.write_csv("results.csv", result_header, rows);
  std::vector<std::string> header = {"latent"};
  header.insert(header.end(), r.regions.begin(), r.regions.end());
  out.write_csv("matrix.csv", header, matrix_rows);
}

// Per region: G(-r e_i), G(+r e_i) in region colours and the distance map, one row per latent.
void render_region_grids(StudyOutput& out, const TrainedModel& model, const std::vector<Vertices>& shapes, const TraversalOptions& o,
                         const DistanceUnit& unit, const TraversalResult& r) {
  const Mesh& t = model.template_mesh();
  const int kappa = model.kappa();
  Mesh framing = t;
  framing.V = shapes.back();
  GridOptions grid;
  grid.cell_width = grid.cell_height = o.figure_size;
  char range_text[32];
  std::snprintf(range_text, sizeof range_text, "%g", o.range);
  grid.column_labels = {std::string("G(-") + range_text + " e_i)", std::string("G(+") + range_text + " e_i)", unit.titled("distance")};
  for (size_t region = 0; region < r.regions.size(); ++region) {
    std::vector<std::vector<GridCell>> cells;
    grid.row_labels.clear();
    const double region_max = r.distances.middleRows(static_cast<Eigen::Index>(region) * kappa, kappa).maxCoeff();  // one scale per figure
    for (int k = 0; k < kappa; ++k) {
      const int i = static_cast<int>(region) * kappa + k;
      ScalarField field;
      field.values = r.distances.row(i).transpose().cast<double>();
      field.max = region_max;
      field.title = unit.titled("distance");
      cells.push_back({{shapes[static_cast<size_t>(2 * i + 1)], t.C, std::nullopt, ""},
                       {shapes[static_cast<size_t>(2 * i)], t.C, std::nullopt, ""},
                       {shapes.back(), Colours(), field, ""}});
      grid.row_labels.push_back(r.latents[static_cast<size_t>(i)].latent);
    }
    grid.title = "traversals of the " + r.regions[region] + " latents";
    const std::string file = "traversal_" + r.regions[region] + ".png";
    render_grid_png(framing, cells, out.folder() / file, grid);
    out.add_figure(file);
  }
}

// The paper's traversal plot: per region, the mean distance against the latent index.
void render_distance_chart(StudyOutput& out, const DistanceUnit& unit, const TraversalResult& r) {
  const std::vector<Rgb> colours = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44}, {214, 39, 40}, {148, 103, 189}, {140, 86, 75},
                                    {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}, {0, 0, 0}, {120, 60, 160}};
  std::vector<ChartSeries> series;
  for (size_t region = 0; region < r.regions.size(); ++region) {
    ChartSeries s{r.regions[region], {}, {}, colours[region % colours.size()], region >= colours.size(), false};
    for (Eigen::Index i = 0; i < r.matrix.rows(); ++i) {
      s.x.push_back(static_cast<double>(i + 1));
      s.y.push_back(r.matrix(i, static_cast<Eigen::Index>(region)));
    }
    series.push_back(s);
  }
  ChartOptions chart;
  chart.title = "mean distance between G(+r e_i) and G(-r e_i) per region";
  chart.x_label = "latent i (kappa per region, in region order)";
  chart.y_label = unit.titled("mean distance");
  chart.width = 900;
  render_line_chart_png(series, out.folder() / "traversal_distances.png", chart);
  out.add_figure("traversal_distances.png");
}

TraversalSummary make_summary(const StudyOutput& out, const TraversalOptions& o, const DistanceUnit& unit, const TraversalResult& r,
                              int kappa) {
  TraversalSummary s;
  s.header = out.header();
  s.model = fs::absolute(o.model_dir).lexically_normal().string();
  const nlohmann::json manifest = ModelDirectory(o.model_dir).read_manifest();
  if (manifest.contains("training") && manifest["training"].contains("arch")) s.arch = manifest["training"]["arch"].get<std::string>();
  s.range = o.range;
  s.unit = unit.name;
  s.mm_per_unit = unit.mm_per_unit;
  s.latents = static_cast<int>(r.latents.size());
  s.chance_share = 1.0 / static_cast<double>(r.regions.size());
  double share_sum = 0, factor_share_sum = 0, own_distance_sum = 0;
  std::vector<double> region_share(r.regions.size(), 0.0);
  for (size_t i = 0; i < r.latents.size(); ++i) {
    const LatentTraversal& t = r.latents[i];
    share_sum += t.in_region_share;
    own_distance_sum += t.own_region_mean_distance;
    region_share[i / static_cast<size_t>(kappa)] += t.in_region_share / kappa;
    if (t.factors) factor_share_sum += t.factors->own_region_factor_share;
  }
  s.mean_in_region_share = share_sum / s.latents;
  s.mean_own_region_distance = own_distance_sum / s.latents;
  if (!r.factor_names.empty()) {
    s.factors = fs::absolute(o.factors).lexically_normal().string();
    s.mean_own_region_factor_share = factor_share_sum / s.latents;
  }
  for (size_t region = 0; region < r.regions.size(); ++region) s.in_region_share_by_region[r.regions[region]] = region_share[region];
  return s;
}

}  // namespace

// The progress lines are left to the caller: the study prints nothing while it works.
TraversalResult run_traversals(const TraversalOptions& o) {
  check_options(o);
  const DistanceUnit unit = distance_unit(o.mm_per_unit, ModelDirectory(o.model_dir).read_manifest(), o.model_dir.string());
  StudyOutput out(o.out, o.force, StudyKind::Traversals, o.command_line);
  const auto model = TrainedModel::load(o.model_dir, o.device, o.threads);
  const std::vector<Vertices> shapes = traversal_shapes(*model, o.range);
  const FactorFit fit = fit_factors(o);
  TraversalResult result;
  traverse_latents(*model, shapes, fit, unit.mm_per_unit, result);
  write_tables(out, result);
  if (out.figures_possible()) {
    render_region_grids(out, *model, shapes, o, unit, result);
    render_distance_chart(out, unit, result);
  }
  write_npy(out.folder() / "distances.npy", result.distances.data(),
            {static_cast<std::int64_t>(result.distances.rows()), static_cast<std::int64_t>(result.distances.cols())});
  result.summary = make_summary(out, o, unit, result, model->kappa());
  out.commit(result.summary);
  result.folder = out.destination();
  return result;
}

}  // namespace ledvae
