#include "studies/compare_study.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <limits>
#include <memory>

#include "analysis/core/errors.h"
#include "analysis/core/parallel.h"
#include "analysis/core/random.h"
#include "analysis/geometry/normals.h"
#include "analysis/shape/model_directory.h"
#include "analysis/stats/group_tests.h"
#include "encoder/trained_model.h"
#include "studies/effect_maps.h"
#include "studies/study_data.h"
#include "viz/charts.h"
#include "viz/render.h"
#include "workflows/region_reliability.h"

namespace ledvae {

namespace fs = std::filesystem;
using nlohmann::json;

// ---- the study ----------------------------------------------------------------------------------

namespace {

using Rows = std::vector<size_t>;

Eigen::MatrixXd block_values(const NumericTable& t, const Block& b, const Rows& rows) {
  Eigen::MatrixXd Y(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(b.columns.size()));
  for (size_t i = 0; i < rows.size(); ++i)
    for (size_t k = 0; k < b.columns.size(); ++k) Y(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = t.values(static_cast<Eigen::Index>(rows[i]), b.columns[k]);
  return Y;
}

// The group of every analysed subject, the levels and the reference.
struct Groups {
  std::vector<std::string> labels;  // per row of the code table
  std::map<std::string, int> count;
  std::vector<std::string> levels;  // sorted
  std::string reference;
  std::vector<std::string> others;      // the levels but the reference, sorted
  std::map<std::string, Rows> rows_of;  // level -> rows of the code table
  Rows all_rows;                        // 0 .. n-1
};

struct CompareData {
  NumericTable codes;
  CsvTable subjects;
  Groups groups;
  CovariateDesign covariates;
  bool two_groups = false;  // two levels, no covariates: Hotelling's T^2
};

Groups read_groups(const CsvTable& subjects, const Rows& rows, const CompareOptions& o) {
  const int group_col = subjects.column(o.group);
  Groups g;
  for (size_t r : rows) {
    const std::string& label = subjects.rows[r][static_cast<size_t>(group_col)];
    if (is_missing_cell(label))
      throw InputError(subjects.file + ": line " + std::to_string(subjects.line_numbers[r]) + ": subject '" +
                       subjects.rows[r][static_cast<size_t>(subjects.column("subject"))] + "' has no " + o.group + " label");
    g.labels.push_back(label);
    ++g.count[label];
  }
  if (g.count.size() < 2) throw InputError(subjects.file + ", column '" + o.group + "': only one group ('" + g.labels.front() + "')");
  for (const auto& [level, n] : g.count) g.levels.push_back(level);
  g.reference = g.levels.front();
  if (o.reference) {
    g.reference = *o.reference;
    if (!g.count.count(g.reference)) throw UsageError("--reference '" + g.reference + "' is not a level of " + o.group);
  }
  for (const auto& l : g.levels)
    if (l != g.reference) g.others.push_back(l);
  for (size_t i = 0; i < g.labels.size(); ++i) {
    g.all_rows.push_back(i);
    g.rows_of[g.labels[i]].push_back(i);
  }
  return g;
}

// The per-region test needs more subjects per group than latents (unless the covariance is shrunk).
void require_group_sizes(const CompareData& d, const CompareOptions& o) {
  if (o.shrinkage && !d.two_groups) throw UsageError("--shrinkage applies to two groups without covariates");
  size_t widest = 0;
  for (const Block& b : d.codes.blocks) widest = std::max(widest, b.columns.size());
  if (o.shrinkage) return;
  for (const auto& [level, n] : d.groups.count)
    if (n < static_cast<int>(widest) + 1)
      throw InputError("group '" + level + "' of " + o.group + " has " + std::to_string(n) + " subject(s); the per-region test on " +
                       std::to_string(widest) + " latents needs at least " + std::to_string(widest + 1) + " per group");
}

CompareData read_compare_data(const CompareOptions& o) {
  CompareData d;
  d.codes = read_numeric_table(o.codes, {}, true);
  d.subjects = read_csv(o.subjects);
  d.subjects.column(o.group);  // an unknown group column is refused before the subjects are matched
  const Rows rows = match_subjects(d.subjects, d.codes.ids, d.codes.file);
  require_no_constant_columns(d.codes);
  d.groups = read_groups(d.subjects, rows, o);
  d.two_groups = d.groups.levels.size() == 2 && o.covariates.empty();
  require_group_sizes(d, o);
  d.covariates = covariate_design(d.subjects, rows, o.covariates);
  return d;
}

// The linear models of the MANOVA / MANCOVA: codes ~ 1 + covariates (reduced) against
// codes ~ 1 + covariates + one indicator per non-reference level (full).
struct Design {
  Eigen::MatrixXd reduced, full;
};

Design group_design(const CompareData& d) {
  const Eigen::MatrixXd& cov = d.covariates.columns;
  const Groups& g = d.groups;
  const Eigen::Index n = static_cast<Eigen::Index>(g.labels.size());
  Design x{Eigen::MatrixXd(n, 1 + cov.cols()), Eigen::MatrixXd(n, 1 + cov.cols() + static_cast<Eigen::Index>(g.others.size()))};
  x.reduced.col(0).setOnes();
  x.reduced.rightCols(cov.cols()) = cov;
  x.full.leftCols(x.reduced.cols()) = x.reduced;
  for (size_t k = 0; k < g.others.size(); ++k)
    for (Eigen::Index i = 0; i < n; ++i) x.full(i, x.reduced.cols() + static_cast<Eigen::Index>(k)) = g.labels[static_cast<size_t>(i)] == g.others[k];
  return x;
}

double condition_number(Eigen::MatrixXd Y) {
  Y.rowwise() -= Y.colwise().mean();
  const Eigen::VectorXd l = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Y.transpose() * Y, Eigen::EigenvaluesOnly).eigenvalues();
  return l.minCoeff() > 0 ? l.maxCoeff() / l.minCoeff() : std::numeric_limits<double>::infinity();
}

void set_test(CompareRegion& r, const std::string& test, double statistic, double f, double df1, double df2, double p) {
  r.test = test;
  r.statistic = statistic;
  r.f = f;
  r.df1 = df1;
  r.df2 = df2;
  r.p = p;
}

void hotelling_test(const CompareData& d, const Block& block, const CompareOptions& o, const PermutationOptions& po, CompareRegion& r) {
  const Groups& g = d.groups;
  const Eigen::MatrixXd a = block_values(d.codes, block, g.rows_of.at(g.others[0])), ref = block_values(d.codes, block, g.rows_of.at(g.reference));
  const CovarianceMethod method = o.shrinkage ? CovarianceMethod::Shrinkage : CovarianceMethod::Pooled;
  const HotellingResult h = hotelling_two_sample(a, ref, method);
  set_test(r, o.shrinkage ? "hotelling-shrinkage" : "hotelling", h.t2, h.f, h.df1, h.df2, h.p_value);
  r.shrinkage = h.shrinkage;
  if (o.permutations > 0) r.permutation_p = hotelling_permutation(a, ref, method, po).p_value;
  // With a shrunk covariance T^2 no longer follows the F distribution: the permutation p is the p-value.
  if (o.shrinkage) r.p = r.permutation_p;
}

void pillai_test(const CompareData& d, const Block& block, const Design& x, const CompareOptions& o, const PermutationOptions& po,
                 CompareRegion& r) {
  const Eigen::MatrixXd Y = block_values(d.codes, block, d.groups.all_rows);
  const LinearHypothesisResult h = multivariate_linear_hypothesis(Y, x.reduced, x.full);
  set_test(r, o.covariates.empty() ? "manova-pillai" : "mancova-pillai", h.pillai, h.pillai_f, h.pillai_df1, h.pillai_df2, h.pillai_p);
  r.wilks = h.wilks;
  r.wilks_f = h.wilks_f;
  r.wilks_p = h.wilks_p;
  if (o.permutations > 0) r.permutation_p = linear_hypothesis_permutation(Y, x.reduced, x.full, po).p_value;
}

CompareRegion test_region(const CompareData& d, const Design& x, size_t b, const CompareOptions& o, int threads) {
  const Block& block = d.codes.blocks[b];
  CompareRegion r;
  r.region = block.name;
  r.latents = static_cast<int>(block.columns.size());
  PermutationOptions po;
  po.permutations = o.permutations;
  po.seed = splitmix64(o.seed + b);
  po.threads = threads;
  po.progress_label = "permutations, " + block.name;
  r.condition_number = condition_number(block_values(d.codes, block, d.groups.all_rows));
  try {
    if (d.two_groups) hotelling_test(d, block, o, po, r);
    else pillai_test(d, block, x, o, po, r);
  } catch (const InputError& e) {
    throw InputError(d.codes.file + ", region '" + block.name + "': " + e.what());
  }
  return r;
}

// q-values across regions, of the parametric and of the permutation p-values.
void adjust_regions(std::vector<CompareRegion>& results, const CompareOptions& o) {
  Eigen::VectorXd p(static_cast<Eigen::Index>(results.size())), pp(p.size());
  for (size_t b = 0; b < results.size(); ++b) {
    p[static_cast<Eigen::Index>(b)] = results[b].p;
    pp[static_cast<Eigen::Index>(b)] = o.permutations > 0 ? results[b].permutation_p : 1.0;
  }
  const Eigen::VectorXd q = adjust_p_values(p, o.adjustment), pq = adjust_p_values(pp, o.adjustment);
  for (size_t b = 0; b < results.size(); ++b) {
    results[b].q = q[static_cast<Eigen::Index>(b)];
    if (o.permutations > 0) results[b].permutation_q = pq[static_cast<Eigen::Index>(b)];
  }
}

std::vector<CompareRegion> test_regions(const CompareData& d, const CompareOptions& o, int threads) {
  const Design x = group_design(d);
  std::vector<CompareRegion> results;
  for (size_t b = 0; b < d.codes.blocks.size(); ++b) results.push_back(test_region(d, x, b, o, threads));
  adjust_regions(results, o);
  return results;
}

// Per region, the study's subjects whose registration regions.csv marks unreliable there.
void count_unreliable_registrations(std::vector<CompareRegion>& results, const CompareData& d, const CompareOptions& o) {
  if (o.registration_regions.empty()) return;
  const RegionReliabilityTable table = read_region_reliability(o.registration_regions);
  std::vector<std::string> missing;
  for (const std::string& id : d.codes.ids)
    if (!table.count(id)) missing.push_back(id);
  if (!missing.empty())
    throw InputError(o.registration_regions.string() + ": " + std::to_string(missing.size()) + " of the " +
                     std::to_string(d.codes.ids.size()) + " subjects have no rows (first: '" + missing.front() +
                     "'); give the regions.csv of the registration that made these codes");
  for (CompareRegion& r : results) {
    r.unreliable_registrations = 0;
    for (const std::string& id : d.codes.ids) {
      const auto& regions = table.at(id);
      const auto it = regions.find(r.region);
      if (it == regions.end())
        throw InputError(o.registration_regions.string() + ": subject '" + id + "' has no row for region '" + r.region + "'");
      r.unreliable_registrations += !it->second;
    }
    r.registration_unreliable = r.unreliable_registrations > o.max_unreliable_share * static_cast<double>(d.codes.ids.size());
  }
}

void write_results_table(const StudyOutput& out, const CompareData& d, const std::vector<CompareRegion>& results) {
  std::vector<std::string> header = {"region", "latents", "test"};
  for (const auto& l : d.groups.levels) header.push_back("n_" + l);
  for (const char* h : {"statistic", "f", "df1", "df2", "p", "q", "permutation_p", "permutation_q", "wilks", "wilks_f", "wilks_p", "shrinkage", "condition_number"})
    header.push_back(h);
  std::vector<std::vector<std::string>> table;
  for (const CompareRegion& r : results) {
    std::vector<std::string> row = {r.region, std::to_string(r.latents), r.test};
    for (const auto& l : d.groups.levels) row.push_back(std::to_string(d.groups.count.at(l)));
    for (double v : {r.statistic, r.f, r.df1, r.df2, r.p, r.q, r.permutation_p, r.permutation_q, r.wilks, r.wilks_f, r.wilks_p, r.shrinkage, r.condition_number})
      row.push_back(format_number(v));
    if (r.unreliable_registrations >= 0) {
      row.push_back(std::to_string(r.unreliable_registrations));
      row.push_back(r.registration_unreliable ? "1" : "0");
    }
    table.push_back(row);
  }
  if (!results.empty() && results.front().unreliable_registrations >= 0) {
    header.push_back("unreliable_registrations");
    header.push_back("registration_unreliable");
  }
  out.write_csv("results.csv", header, table);
}

Eigen::VectorXd column_values(const NumericTable& t, int column, const Rows& rows) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(rows.size()));
  for (size_t i = 0; i < rows.size(); ++i) v[static_cast<Eigen::Index>(i)] = t.values(static_cast<Eigen::Index>(rows[i]), column);
  return v;
}

// latents.csv: per latent, each level against the reference (Welch t, Cohen's d, q across all of them).
void write_latent_table(const StudyOutput& out, const CompareData& d, Adjustment adjustment) {
  const Groups& g = d.groups;
  std::vector<std::vector<std::string>> latent_rows;
  std::vector<WelchResult> welch;
  for (const std::string& level : g.others)
    for (const Block& block : d.codes.blocks)
      for (int c : block.columns) {
        welch.push_back(welch_t(column_values(d.codes, c, g.rows_of.at(level)), column_values(d.codes, c, g.rows_of.at(g.reference))));
        latent_rows.push_back({block.name, d.codes.columns[static_cast<size_t>(c)], level, g.reference});
      }
  Eigen::VectorXd wp(static_cast<Eigen::Index>(welch.size()));
  for (size_t i = 0; i < welch.size(); ++i) wp[static_cast<Eigen::Index>(i)] = welch[i].p_value;
  const Eigen::VectorXd wq = adjust_p_values(wp, adjustment);
  for (size_t i = 0; i < welch.size(); ++i)
    for (double v : {welch[i].mean_difference, welch[i].t, welch[i].df, welch[i].p_value, wq[static_cast<Eigen::Index>(i)], welch[i].cohens_d})
      latent_rows[i].push_back(format_number(v));
  out.write_csv("latents.csv", {"region", "latent", "level", "reference", "difference", "welch_t", "df", "p", "q", "cohens_d"}, latent_rows);
}

void render_q_chart(StudyOutput& out, const std::vector<CompareRegion>& results) {
  if (!out.figures_possible()) return;
  std::vector<std::string> names;
  std::vector<double> minus_log_q;
  for (const CompareRegion& r : results) {
    names.push_back(r.region);
    minus_log_q.push_back(-std::log10(std::max(r.q, 1e-300)));
  }
  ChartOptions chart;
  chart.title = "group difference per region (dashed: q = 0.05)";
  chart.y_label = "-log10 q";
  chart.width = 720;
  render_bar_chart_png(names, minus_log_q, -std::log10(0.05), out.folder() / "minus_log10_q.png", chart);
  out.add_figure("minus_log10_q.png");
}

CompareSummary compare_summary(const CompareData& d, const CompareOptions& o, const std::vector<CompareRegion>& results) {
  CompareSummary s;
  s.codes = d.codes.file;
  s.subjects = d.subjects.file;
  s.group = o.group;
  s.reference = d.groups.reference;
  s.levels = d.groups.count;
  s.covariates = d.covariates.names;
  s.test = results.empty() ? "" : results.front().test;
  s.p_values = o.shrinkage ? "permutation" : "parametric";
  s.permutations = o.permutations;
  s.seed = o.seed;
  s.adjustment = adjustment_name(o.adjustment);
  for (const CompareRegion& r : results) {
    const bool known = r.unreliable_registrations >= 0;
    s.regions.push_back({r.region, r.p, r.q, o.permutations > 0 ? std::optional<double>(r.permutation_p) : std::nullopt,
                         known ? std::optional<int>(r.unreliable_registrations) : std::nullopt, r.registration_unreliable});
    if (r.registration_unreliable) s.unreliable_registration.push_back(r.region);
    else if (r.q < 0.05) s.significant_at_q_0_05.push_back(r.region);
  }
  return s;
}

// ---- effect maps ---------------------------------------------------------------------------------

struct EffectModel {
  std::unique_ptr<TrainedModel> model;
  std::vector<int> latent_columns;  // of the code table, in the model's latent order
  std::vector<std::string> vertex_region;
  Vertices normals;  // of the template
  DistanceUnit unit;
};

Eigen::RowVectorXd mean_code(const NumericTable& codes, const std::vector<int>& columns, const Rows& members) {
  Eigen::RowVectorXd m = Eigen::RowVectorXd::Zero(static_cast<Eigen::Index>(columns.size()));
  for (size_t i : members)
    for (size_t k = 0; k < columns.size(); ++k) m[static_cast<Eigen::Index>(k)] += codes.values(static_cast<Eigen::Index>(i), columns[k]);
  return m / static_cast<double>(members.size());
}

// Decoded: [0] the reference's mean code, [1] the level's, [2 + r] the reference's with region r's part from the level.
std::vector<Vertices> decode_effect(const TrainedModel& model, const Eigen::RowVectorXd& ref_code, const Eigen::RowVectorXd& level_code) {
  const int R = static_cast<int>(model.region_names().size()), kappa = model.kappa();
  Eigen::MatrixXd batch(R + 2, ref_code.size());
  batch.row(0) = ref_code;
  batch.row(1) = level_code;
  for (int r = 0; r < R; ++r) {
    batch.row(2 + r) = ref_code;
    batch.row(2 + r).segment(r * kappa, kappa) = level_code.segment(r * kappa, kappa);
  }
  return model.generate(batch);
}

std::string effect_stem(const std::string& level) {  // the level as a safe file name
  std::string stem = "effect_" + level;
  for (char& ch : stem)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-') ch = '_';
  return stem;
}

// The whole difference on the reference shape, and each region's part on one colour scale.
void render_effect_figures(const fs::path& folder, const std::string& stem, const std::string& title, const Mesh& shape,
                           const std::vector<NamedField>& fields, const std::vector<CompareRegion>& results, const TrainedModel& model,
                           const DistanceUnit& unit) {
  RenderOptions whole;
  whole.width = 640;
  whole.height = 560;
  whole.field = ScalarField{fields[0].second, ColourMap::Diverging, 0.0, unit.titled(title)};
  render_mesh_png(shape, folder / (stem + ".png"), whole);
  double scale = 0;
  for (size_t f = 1; f < fields.size(); ++f) scale = std::max(scale, fields[f].second.cwiseAbs().maxCoeff());
  std::vector<std::vector<GridCell>> cells;
  for (size_t r = 0; r < model.region_names().size(); ++r) {
    if (r % 4 == 0) cells.emplace_back();
    const std::string& name = model.region_names()[r];
    char caption[96];
    std::snprintf(caption, sizeof caption, "%s", name.c_str());
    for (const CompareRegion& result : results)
      if (result.region == name) std::snprintf(caption, sizeof caption, "%s  q = %.2g", name.c_str(), result.q);
    cells.back().push_back({shape.V, Colours(), ScalarField{fields[1 + r].second, ColourMap::Diverging, scale, unit.name}, caption});
  }
  GridOptions grid;
  grid.title = title + ": each region's code difference alone, decoded";
  render_grid_png(shape, cells, folder / (stem + "_regions.png"), grid);
}

EffectMapSummary write_effect_map(StudyOutput& out, const EffectModel& m, const CompareData& d, const std::vector<CompareRegion>& results,
                                  const std::string& level) {
  const TrainedModel& model = *m.model;
  const Groups& g = d.groups;
  const std::vector<Vertices> decoded = decode_effect(model, mean_code(d.codes, m.latent_columns, g.rows_of.at(g.reference)),
                                                      mean_code(d.codes, m.latent_columns, g.rows_of.at(level)));
  const double scale = m.unit.mm_per_unit;
  std::vector<NamedField> fields = {{"displacement", normal_displacement(decoded[0], decoded[1], m.normals) * scale}};
  EffectMapSummary map;
  for (size_t r = 0; r < model.region_names().size(); ++r) {
    const Eigen::VectorXd dr = normal_displacement(decoded[0], decoded[2 + r], m.normals) * scale;
    fields.push_back({"displacement_" + model.region_names()[r], dr});
    double peak = 0;
    for (int v : model.region_vertices()[r]) peak = std::max(peak, std::fabs(dr[v]));
    map.peak_in_region_displacement[model.region_names()[r]] = peak;
  }
  Mesh shape = model.template_mesh();
  shape.V = decoded[0];
  const std::string stem = effect_stem(level);
  write_displacement_files(out.folder() / stem, shape, m.vertex_region, fields);
  map.files = {stem + ".ply", stem + ".csv"};
  map.max_abs_displacement = fields[0].second.cwiseAbs().maxCoeff();
  if (out.figures_possible()) {
    render_effect_figures(out.folder(), stem, level + " - " + g.reference, shape, fields, results, model, m.unit);
    map.figures = {stem + ".png", stem + "_regions.png"};
  }
  return map;
}

void write_effect_maps(StudyOutput& out, const CompareOptions& o, int threads, const CompareData& d, const std::vector<CompareRegion>& results,
                       CompareSummary& s) {
  EffectModel m;
  m.model = TrainedModel::load(*o.model, o.device, threads);
  m.latent_columns = model_latent_columns(*m.model, d.codes);
  m.vertex_region = vertex_regions(*m.model);
  const Mesh& tmpl = m.model->template_mesh();
  m.normals = vertex_normals(tmpl.V, tmpl.F);
  m.unit = distance_unit(o.mm_per_unit, ModelDirectory(*o.model).read_manifest(), o.model->string());
  s.unit = m.unit.name;
  s.mm_per_unit = m.unit.mm_per_unit;
  for (const std::string& level : d.groups.others) s.effect_maps[level] = write_effect_map(out, m, d, results, level);
  s.model = fs::absolute(*o.model).lexically_normal().string();
}

int resolved_threads(const CompareOptions& o) {
  if (o.permutations < 0) throw UsageError("--permutations must be 0 or more");
  if (o.mm_per_unit && !o.model) throw UsageError("--mm-per-unit scales the effect maps: it needs --model");
  if (!(o.max_unreliable_share >= 0 && o.max_unreliable_share <= 1)) throw UsageError("--max-unreliable-share must be between 0 and 1");
  if (o.shrinkage && o.permutations < 1)
    throw UsageError("--shrinkage needs --permutations: with a shrunk covariance the F distribution does not hold, so its p-values are "
                     "permutation p-values");
  return resolve_threads(o.threads);
}

}  // namespace

CompareResult run_compare(const CompareOptions& options) {
  const int threads = resolved_threads(options);
  StudyOutput out(options.out, options.force, StudyKind::Compare, options.command_line);
  const CompareData d = read_compare_data(options);
  out.set_code_kind(d.codes.code_kind);
  CompareResult result;
  result.regions = test_regions(d, options, threads);
  count_unreliable_registrations(result.regions, d, options);
  write_results_table(out, d, result.regions);
  write_latent_table(out, d, options.adjustment);
  result.summary = compare_summary(d, options, result.regions);
  render_q_chart(out, result.regions);
  if (options.model) write_effect_maps(out, options, threads, d, result.regions, result.summary);
  result.summary.header = out.header();
  out.commit(result.summary);
  result.folder = out.destination();
  return result;
}

}  // namespace ledvae
