#include "studies/normative_study.h"

#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <algorithm>
#include <limits>
#include <set>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/io/csv.h"
#include "studies/study_data.h"
#include "viz/charts.h"

namespace ledvae {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kFormatVersion = 1;

json matrix_json(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

Eigen::MatrixXd matrix_from_json(const json& j, Eigen::Index columns_if_empty) {
  const auto rows = static_cast<Eigen::Index>(j.size());
  const Eigen::Index cols = rows > 0 ? static_cast<Eigen::Index>(j.at(0).size()) : columns_if_empty;
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    if (static_cast<Eigen::Index>(j.at(static_cast<size_t>(r)).size()) != cols) throw InputError("rows of different lengths");
    for (Eigen::Index c = 0; c < cols; ++c) m(r, c) = j.at(static_cast<size_t>(r)).at(static_cast<size_t>(c)).get<double>();
  }
  return m;
}

json block_json(const NormativeBlock& b) {
  const NormativeParameters& p = b.model.parameters();
  json cv = json::array();
  for (double v : p.cv_log_likelihood) cv.push_back(std::isfinite(v) ? json(v) : json(nullptr));  // -inf: the data could not carry that df
  return {{"name", b.name}, {"latents", b.latents}, {"mean_knots", p.mean_knots}, {"spread_knots", p.spread_knots},
          {"spread_coefficients", std::vector<double>(p.spread_coefficients.data(), p.spread_coefficients.data() + p.spread_coefficients.size())},
          {"spread_offset", p.spread_offset}, {"covariates", p.covariates}, {"coefficients", matrix_json(p.coefficients)},
          {"weighted_gram_inverse", matrix_json(p.weighted_gram_inverse)}, {"residual_covariance", matrix_json(p.residual_covariance)},
          {"error_df", p.error_df}, {"cv_log_likelihood", cv}};
}

NormativeBlock block_from_json(const json& j) {
  NormativeParameters p;
  p.mean_knots = j.at("mean_knots").get<std::vector<double>>();
  p.spread_knots = j.at("spread_knots").get<std::vector<double>>();
  const auto spread = j.at("spread_coefficients").get<std::vector<double>>();
  p.spread_coefficients = Eigen::Map<const Eigen::VectorXd>(spread.data(), static_cast<Eigen::Index>(spread.size()));
  p.spread_offset = j.at("spread_offset").get<double>();
  p.covariates = j.at("covariates").get<int>();
  const auto latents = j.at("latents").get<std::vector<std::string>>();
  p.coefficients = matrix_from_json(j.at("coefficients"), static_cast<Eigen::Index>(latents.size()));
  p.weighted_gram_inverse = matrix_from_json(j.at("weighted_gram_inverse"), 0);
  p.residual_covariance = matrix_from_json(j.at("residual_covariance"), 0);
  p.error_df = j.at("error_df").get<double>();
  for (const json& v : j.at("cv_log_likelihood")) p.cv_log_likelihood.push_back(v.is_null() ? -std::numeric_limits<double>::infinity() : v.get<double>());
  return NormativeBlock{j.at("name").get<std::string>(), latents, NormativeModel(std::move(p))};
}

// The predictive spread's largest over its smallest value across the reference's ages.
double spread_ratio(const NormativeModel& m) {
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (int i = 0; i <= 50; ++i) {
    const double g = m.spread(m.age_min() + (m.age_max() - m.age_min()) * i / 50.0);
    lo = std::min(lo, g);
    hi = std::max(hi, g);
  }
  return std::sqrt(hi / lo);
}

}  // namespace

void write_normative_file(const fs::path& file, const NormativeFile& model) {
  json regions = json::array();
  for (const NormativeBlock& b : model.regions) regions.push_back(block_json(b));
  json j = {{"format", "ledvae normative model"}, {"version", kFormatVersion}, {"age", model.age}, {"age_min", model.age_min},
            {"age_max", model.age_max}, {"covariates", model.covariates}, {"design", model.design}, {"levels", model.levels}, {"reference", model.reference},
            {"reference_n", model.reference_n}, {"regions", regions}, {"all", model.all ? block_json(*model.all) : json(nullptr)}};
  if (model.code_kind) j["code_kind"] = code_kind_name(*model.code_kind);
  write_file_atomically(file, [&](std::ostream& out) { out << j.dump(1) << "\n"; });
}

NormativeFile read_normative_file(const fs::path& file) {
  const std::string text = read_file_bytes(file);
  try {
    const json j = json::parse(text);
    if (j.value("format", "") != "ledvae normative model") throw InputError("not a normative model (no \"format\": \"ledvae normative model\")");
    if (j.at("version").get<int>() > kFormatVersion)
      throw InputError("version " + std::to_string(j.at("version").get<int>()) + " is newer than this program reads (" + std::to_string(kFormatVersion) + ")");
    NormativeFile m;
    m.age = j.at("age").get<std::string>();
    m.age_min = j.at("age_min").get<double>();
    m.age_max = j.at("age_max").get<double>();
    m.covariates = j.at("covariates").get<std::vector<std::string>>();
    m.design = j.at("design").get<std::vector<std::string>>();
    m.levels = j.at("levels").get<std::map<std::string, std::vector<std::string>>>();
    m.reference = j.at("reference").get<std::string>();
    m.reference_n = j.at("reference_n").get<std::size_t>();
    if (j.contains("code_kind")) m.code_kind = parse_code_kind(j.at("code_kind").get<std::string>());
    for (const json& b : j.at("regions")) m.regions.push_back(block_from_json(b));
    if (!j.at("all").is_null()) m.all = block_from_json(j.at("all"));
    for (const NormativeBlock& b : m.regions)
      if (b.model.parameters().covariates != static_cast<int>(m.design.size()))
        throw InputError("block '" + b.name + "' has " + std::to_string(b.model.parameters().covariates) + " covariate columns, the file names " +
                         std::to_string(m.design.size()));
    return m;
  } catch (const InputError& e) {
    throw InputError(file.string() + ": " + e.what());
  } catch (const json::exception& e) {
    throw InputError(file.string() + ": not a readable normative model (" + e.what() + ")");
  }
}

Eigen::RowVectorXd normative_design_row(const NormativeFile& model, const std::map<std::string, std::string>& values) {
  for (const auto& [name, value] : values)
    if (std::find(model.covariates.begin(), model.covariates.end(), name) == model.covariates.end()) {
      std::string known;
      for (const std::string& c : model.covariates) known += (known.empty() ? "" : ", ") + c;
      throw InputError("the normative model has no covariate '" + name + "' (its covariates: " + (known.empty() ? "none" : known) + ")");
    }
  for (const std::string& c : model.covariates) {
    if (!values.count(c)) throw InputError("the normative model needs the subject's '" + c + "' (--covariate " + c + "=VALUE)");
    const auto levels = model.levels.find(c);
    if (levels != model.levels.end() && std::find(levels->second.begin(), levels->second.end(), values.at(c)) == levels->second.end()) {
      std::string known;
      for (const std::string& l : levels->second) known += (known.empty() ? "" : ", ") + l;
      throw InputError("covariate '" + c + "': the reference has no subject with '" + values.at(c) + "' (its levels: " + known + ")");
    }
  }
  Eigen::RowVectorXd row(static_cast<Eigen::Index>(model.design.size()));
  for (size_t k = 0; k < model.design.size(); ++k) {
    const std::string& name = model.design[k];
    const size_t eq = name.find('=');
    if (eq != std::string::npos) {
      row(static_cast<Eigen::Index>(k)) = values.at(name.substr(0, eq)) == name.substr(eq + 1) ? 1 : 0;
      continue;
    }
    const std::string& cell = values.at(name);
    if (!is_number(cell)) throw InputError("covariate '" + name + "': '" + cell + "' is not a number");
    row(static_cast<Eigen::Index>(k)) = std::stod(cell);
  }
  return row;
}

std::vector<GrowthChartPanel> growth_chart_panels(const NormativeFile& model, const Eigen::RowVectorXd& covariates,
                                                  const std::optional<GrowthChartSubject>& subject) {
  std::vector<GrowthChartPanel> panels;
  for (size_t r = 0; r < model.regions.size(); ++r) {
    const NormativeModel& m = model.regions[r].model;
    int latent = 0;
    if (subject) {
      const NormativeDeviation d = m.deviation(subject->age, covariates, subject->codes.at(r));
      d.t.cwiseAbs().maxCoeff(&latent);
    }
    GrowthChartPanel p;
    p.region = model.regions[r].name;
    p.latent = model.regions[r].latents[static_cast<size_t>(latent)];
    const double t975 = boost::math::quantile(boost::math::students_t_distribution<double>(m.error_df()), 0.975);
    for (int i = 0; i <= 60; ++i) {
      const double a = m.age_min() + (m.age_max() - m.age_min()) * i / 60.0;
      const NormativeModel::Band band = m.band(a, covariates);
      p.age.push_back(a);
      p.mean.push_back(band.mean(latent));
      p.lower.push_back(band.mean(latent) - t975 * band.sd(latent));
      p.upper.push_back(band.mean(latent) + t975 * band.sd(latent));
    }
    if (subject) p.subject = std::make_pair(subject->age, subject->codes.at(r)(latent));
    panels.push_back(std::move(p));
  }
  return panels;
}

void render_growth_charts(const std::vector<GrowthChartPanel>& panels, const std::string& age_name, const fs::path& png) {
  std::vector<ChartPanel> charts;
  for (const GrowthChartPanel& p : panels) {
    ChartPanel c;
    c.title = p.region + " (" + p.latent + ")";
    c.series.push_back({"normative mean", p.age, p.mean, Rgb{40, 90, 170}, false, false});
    c.series.push_back({"2.5 %", p.age, p.lower, Rgb{120, 120, 120}, true, false});
    c.series.push_back({"97.5 %", p.age, p.upper, Rgb{120, 120, 120}, true, false});
    if (p.subject) c.series.push_back({"subject", {p.subject->first}, {p.subject->second}, Rgb{200, 30, 30}, false, true});
    charts.push_back(std::move(c));
  }
  ChartOptions o;
  o.width = 360;
  o.height = 260;
  o.x_label = age_name;
  o.y_label = "code";
  render_line_chart_grid_png(charts, 4, png, o);
}

void to_json(json& j, const NormativeSummary& s) {
  json blocks = json::array();
  for (const NormativeSummary::Block& b : s.blocks)
    blocks.push_back({{"name", b.name}, {"latents", b.latents}, {"age_df", b.age_df}, {"spread_df", b.spread_df}, {"error_df", b.error_df},
                      {"spread_ratio", b.spread_ratio}});
  j = s.header;
  j.update({{"reference", s.reference}, {"reference_subjects", s.reference_subjects}, {"age", s.age}, {"reference_n", s.reference_n},
            {"age_min", s.age_min}, {"age_max", s.age_max}, {"covariates", s.covariates}, {"blocks", blocks}, {"all_note", s.all_note},
            {"model_file", "normative.json"}});
}

StudyResult<NormativeSummary> run_normative(const NormativeOptions& o) {
  if (o.reference_subjects.empty()) throw UsageError("--reference-subjects is required: the reference's ages (and covariates) are in it");
  const NumericTable codes = read_numeric_table(o.reference, {}, true);
  const CsvTable subjects = read_csv(o.reference_subjects);
  const std::vector<size_t> rows = match_subjects(subjects, codes.ids, codes.file, true);
  const CovariateDesign ages = covariate_design(subjects, rows, {o.age});
  if (ages.names.size() != 1 || ages.names[0] != o.age)
    throw InputError(subjects.file + ", column '" + o.age + "': the age column must be numeric");
  const Eigen::VectorXd age = ages.columns.col(0);
  const CovariateDesign covariates = o.covariates.empty() ? CovariateDesign{Eigen::MatrixXd(age.size(), 0), {}} : covariate_design(subjects, rows, o.covariates);
  StudyOutput out(o.out, o.force, StudyKind::Normative, o.command_line);
  out.set_code_kind(codes.code_kind);

  NormativeFile model;
  model.age = o.age;
  model.age_min = age.minCoeff();
  model.age_max = age.maxCoeff();
  model.covariates = o.covariates;
  model.design = covariates.names;
  for (const std::string& c : o.covariates) {
    bool categorical = false;
    for (const std::string& name : covariates.names) categorical = categorical || name.rfind(c + "=", 0) == 0;
    if (!categorical) continue;
    std::set<std::string> levels;
    for (size_t r : rows) levels.insert(subjects.rows[r][static_cast<size_t>(subjects.column(c))]);
    model.levels[c] = std::vector<std::string>(levels.begin(), levels.end());
  }
  model.code_kind = codes.code_kind;
  model.reference_n = codes.ids.size();
  model.reference = fs::absolute(o.reference).lexically_normal().string();
  NormativeSummary summary;
  auto fit_block = [&](const std::string& name, const std::vector<int>& columns) {
    std::vector<std::string> latents;
    for (int c : columns) latents.push_back(codes.columns[static_cast<size_t>(c)]);
    try {
      return NormativeBlock{name, latents, NormativeModel::fit(age, covariates.columns, codes.values(Eigen::all, columns), o.fit)};
    } catch (const InputError& e) {
      throw InputError(codes.file + ", " + (name == "all" ? std::string("all latents") : "region '" + name + "'") + ": " + e.what());
    }
  };
  for (const Block& b : codes.blocks) model.regions.push_back(fit_block(b.name, b.columns));
  std::vector<int> every;
  for (const Block& b : codes.blocks) every.insert(every.end(), b.columns.begin(), b.columns.end());
  try {
    model.all = fit_block("all", every);
  } catch (const InputError& e) {
    summary.all_note = e.what();
  }
  write_normative_file(out.folder() / "normative.json", model);

  std::vector<std::vector<std::string>> fit_rows, band_rows;
  const Eigen::RowVectorXd baseline = Eigen::RowVectorXd::Zero(static_cast<Eigen::Index>(model.design.size()));
  std::vector<const NormativeBlock*> blocks;
  for (const NormativeBlock& b : model.regions) blocks.push_back(&b);
  if (model.all) blocks.push_back(&*model.all);
  for (const NormativeBlock* b : blocks) {
    const NormativeModel& m = b->model;
    summary.blocks.push_back({b->name, m.latents(), m.age_df(), m.spread_df(), m.error_df(), spread_ratio(m)});
    fit_rows.push_back({b->name, std::to_string(m.latents()), std::to_string(m.age_df()), std::to_string(m.spread_df()), format_number(m.error_df()),
                        format_number(summary.blocks.back().spread_ratio)});
    if (b == &*model.all && model.all) continue;  // the growth charts are per region
    const double t975 = boost::math::quantile(boost::math::students_t_distribution<double>(m.error_df()), 0.975);
    for (int i = 0; i <= 40; ++i) {
      const double a = model.age_min + (model.age_max - model.age_min) * i / 40.0;
      const NormativeModel::Band band = m.band(a, baseline);
      for (int k = 0; k < m.latents(); ++k)
        band_rows.push_back({b->name, b->latents[static_cast<size_t>(k)], format_number(a), format_number(band.mean(k)),
                             format_number(band.mean(k) - t975 * band.sd(k)), format_number(band.mean(k) + t975 * band.sd(k))});
    }
  }
  if (out.figures_possible()) {
    render_growth_charts(growth_chart_panels(model, baseline), o.age, out.folder() / "growth_charts.png");
    out.add_figure("growth_charts.png");
  }
  out.write_csv("fit.csv", {"block", "latents", "age_df", "spread_df", "error_df", "spread_ratio"}, fit_rows);
  out.write_csv("bands.csv", {"block", "latent", o.age, "mean", "lower_2.5", "upper_97.5"}, band_rows);
  summary.reference = model.reference;
  summary.reference_subjects = fs::absolute(o.reference_subjects).lexically_normal().string();
  summary.age = o.age;
  summary.reference_n = model.reference_n;
  summary.age_min = model.age_min;
  summary.age_max = model.age_max;
  summary.covariates = o.covariates;
  summary.header = out.header();
  out.commit(summary);
  return {summary, out.destination()};
}

}  // namespace ledvae
