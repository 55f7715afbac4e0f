#include "studies/locality_study.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"
#include "analysis/geometry/graph.h"
#include "analysis/shape/code_locality.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/eigenprojection_codes.h"
#include "analysis/shape/model_directory.h"
#include "studies/json_fields.h"
#include "studies/study_data.h"
#include "viz/charts.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

template <class F> void fields(LocalityCodes& c, const F& f) {
  f("codes", c.codes), f("off_diagonal_share", c.off_diagonal_share), f("mean_own_change", c.mean_own_change),
      f("largest_leak", c.largest_leak), f("largest_leak_from", c.largest_leak_from), f("largest_leak_to", c.largest_leak_to);
}

template <class F> void fields(RegionAgreement& a, const F& f) {
  f("region", a.region), f("correlation", a.correlation), f("mean_abs_difference", a.mean_abs_difference);
}

template <class F> void fields(LocalitySummary& s, const F& f) {
  f("model", s.model), f("meshes", s.meshes), f("perturbations_per_region", s.perturbations_per_region), f("modes", s.modes),
      f("bumps", s.bumps), f("fade_hops", s.fade_hops), f("codes", s.codes);
}

}  // namespace

LEDVAE_JSON_FROM_FIELDS(LocalityCodes)
LEDVAE_JSON_FROM_FIELDS(RegionAgreement)

void to_json(nlohmann::json& j, const LocalitySummary& s) {
  j = s.header;
  fields(for_writing(s), JsonWriter{j});
  if (!s.arch.empty()) j["arch"] = s.arch;
  if (!s.encoder.empty()) j["encoder"] = s.encoder;
  if (!s.agreement.empty()) {
    j["agreement"] = s.agreement;
    j["smallest_agreement"] = s.smallest_agreement;
  }
}

void from_json(const nlohmann::json& j, LocalitySummary& s) {
  s = LocalitySummary();
  s.header = j.get<StudyHeader>();
  fields(s, JsonReader{j});
  s.arch = j.value("arch", "");
  s.encoder = j.value("encoder", "");
  if (j.contains("agreement")) {
    j["agreement"].get_to(s.agreement);
    s.smallest_agreement = j.at("smallest_agreement").get<double>();
  }
}

namespace {

std::vector<CodeKind> code_kinds(const LocalityOptions& o, const nlohmann::json& manifest) {
  if (!o.codes.empty()) return o.codes;
  std::vector<CodeKind> kinds{CodeKind::Eigenprojection};
  if (manifest.contains("training")) kinds.push_back(CodeKind::Mu);
  return kinds;
}

void check_options(const LocalityOptions& o) {
  if (o.modes < 1) throw UsageError("--modes must be at least 1");
  if (o.bumps < 0) throw UsageError("--bumps must be 0 or more");
  if (o.meshes < 2) throw UsageError("--meshes must be at least 2");
  if (o.fade_hops < 1) throw UsageError("--fade-hops must be at least 1");
}

LocalityCodes summarise(const std::string& kind, const Eigen::MatrixXd& change, const std::vector<std::string>& regions) {
  LocalityCodes c;
  c.codes = kind;
  c.off_diagonal_share = off_diagonal_share(change);
  c.mean_own_change = change.diagonal().mean();
  for (Eigen::Index p = 0; p < change.rows(); ++p)
    for (Eigen::Index w = 0; w < change.cols(); ++w)
      if (p != w && change(p, w) > c.largest_leak) {
        c.largest_leak = change(p, w);
        c.largest_leak_from = regions[static_cast<size_t>(p)];
        c.largest_leak_to = regions[static_cast<size_t>(w)];
      }
  return c;
}

void write_tables(const StudyOutput& out, const LocalityResult& r) {
  const std::vector<std::string>& regions = r.regions;
  std::vector<std::string> header{"perturbed_region"};
  header.insert(header.end(), regions.begin(), regions.end());
  std::vector<std::vector<std::string>> results;
  for (size_t k = 0; k < r.change.size(); ++k) {
    const Eigen::MatrixXd& m = r.change[k];
    std::vector<std::vector<std::string>> rows;
    for (Eigen::Index p = 0; p < m.rows(); ++p) {
      std::vector<std::string> row{regions[static_cast<size_t>(p)]};
      for (Eigen::Index w = 0; w < m.cols(); ++w) row.push_back(format_number(m(p, w)));
      rows.push_back(row);
      const double leak = m.row(p).sum() - m(p, p);
      results.push_back({r.summary.codes[k].codes, regions[static_cast<size_t>(p)], format_number(m(p, p)), format_number(leak),
                         format_number(m.row(p).sum() > 0 ? leak / m.row(p).sum() : 0.0)});
    }
    out.write_csv("matrix_" + r.summary.codes[k].codes + ".csv", header, rows);
  }
  out.write_csv("results.csv", {"codes", "perturbed_region", "own_change_sd", "leaked_change_sd", "off_diagonal_share"}, results);
  if (!r.summary.agreement.empty()) {
    std::vector<std::vector<std::string>> rows;
    for (const RegionAgreement& a : r.summary.agreement)
      rows.push_back({a.region, format_number(a.correlation), format_number(a.mean_abs_difference)});
    out.write_csv("agreement.csv", {"region", "corr_mu_zhat", "mean_abs_mu_minus_zhat"}, rows);
  }
}

void render_figures(StudyOutput& out, const LocalityResult& r) {
  if (!out.figures_possible()) return;
  for (size_t k = 0; k < r.change.size(); ++k) {
    const std::string name = "locality_" + r.summary.codes[k].codes + ".png";
    ChartOptions c;
    c.width = 760;
    c.height = 640;
    char title[160];
    std::snprintf(title, sizeof title, "%s: mean code change (sd) — off-diagonal share %.1f %%", r.summary.codes[k].codes.c_str(),
                  100 * r.summary.codes[k].off_diagonal_share);
    c.title = title;
    c.x_label = "codes of region";
    c.y_label = "perturbed region";
    render_heat_map_png(r.change[k], r.regions, r.regions, out.folder() / name, c);
    out.add_figure(name);
  }
}

}  // namespace

// The progress lines are left to the caller (the command's table, the demo's headline); the bar is the study's.
LocalityResult run_locality_study(const LocalityOptions& o) {
  check_options(o);
  StudyOutput out(o.out, o.force, StudyKind::Locality, o.command_line);
  const ModelDirectory dir(o.model_dir);
  const PreparedModel model = read_prepared_model(dir);
  const std::vector<CodeKind> kinds = code_kinds(o, model.manifest);
  std::vector<std::unique_ptr<ShapeCoder>> coders;
  for (CodeKind kind : kinds) coders.push_back(ShapeCoder::load(o.model_dir, kind, o.device, o.threads));
  const SplitSubjects test = dir.split("test"), train = dir.split("train");
  if (test.cache_rows.size() < 2) throw InputError(dir.split_file().string() + ": fewer than two test meshes");
  const CoordinateCache cache(dir.coordinates_file());
  std::vector<Vertices> test_meshes;
  for (long long row : test.cache_rows) test_meshes.push_back(cache.subject(row));

  LocalityResult result;
  result.regions = model.region_names;
  LocalitySummary& s = result.summary;
  s.model = fs::absolute(o.model_dir).lexically_normal().string();
  if (model.manifest.contains("training")) {
    const nlohmann::json& t = model.manifest["training"];
    s.arch = t.value("arch", "");
    // Models trained before the choice was recorded have the paper's spiral encoder.
    const bool has_encoder = s.arch == "led-vae" || s.arch == "vae" || s.arch == "dip-vae-i" || s.arch == "sd-vae";
    if (has_encoder) s.encoder = t.value("encoder", "spiral");
  }
  s.meshes = std::min<int>(o.meshes, static_cast<int>(test_meshes.size()));
  s.modes = o.modes;
  s.bumps = o.bumps;
  s.fade_hops = o.fade_hops;

  std::vector<MeshEncoder> encoders;
  for (const auto& coder : coders) encoders.push_back([&coder](const std::vector<Vertices>& meshes) { return coder->encode(meshes); });
  ProgressBar bar("locality", static_cast<int>(model.region_names.size()));
  const CodeLocality measured =
      measure_code_locality(model, cache, train.cache_rows, test_meshes, encoders, coders.front()->kappa(), o, [&] { bar.advance(); });
  bar.finish();
  s.perturbations_per_region = measured.perturbations_per_region;
  result.change = measured.change;
  for (size_t k = 0; k < kinds.size(); ++k)
    if (kinds[k] == CodeKind::Mu) {
      const Eigen::MatrixXd zhat = eigenprojection_codes(model, test_meshes, o.threads);
      s.agreement = code_agreement(measured.codes[k], zhat, model.region_names, coders[k]->kappa());
      s.smallest_agreement = smallest_correlation(s.agreement);
    }
  for (size_t k = 0; k < kinds.size(); ++k) s.codes.push_back(summarise(code_kind_name(kinds[k]), result.change[k], result.regions));
  write_tables(out, result);
  render_figures(out, result);
  s.header = out.header();
  out.commit(s);
  result.folder = out.destination();
  return result;
}

}  // namespace ledvae
