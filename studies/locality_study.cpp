#include "studies/locality_study.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"
#include "analysis/geometry/graph.h"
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
  if (j.contains("agreement")) {
    j["agreement"].get_to(s.agreement);
    s.smallest_agreement = j.at("smallest_agreement").get<double>();
  }
}

double off_diagonal_share(const Eigen::MatrixXd& change) {
  double off = 0;
  for (Eigen::Index p = 0; p < change.rows(); ++p)
    for (Eigen::Index w = 0; w < change.cols(); ++w)
      if (p != w) off += change(p, w);
  const double total = off + change.diagonal().sum();
  return total > 0 ? off / total : 0.0;
}

namespace {

// A perturbation of one region: displacements of its vertices (N_w x 3, raw units, border-faded).
struct RegionPerturbations {
  std::vector<Vertices> displacements;
};

// The region's training displacements X - M (n x 3 N_w, rows in training order, xyz interleaved).
Eigen::MatrixXd region_training_displacements(const CoordinateCache& cache, const std::vector<long long>& rows,
                                              const Vertices& mean, const std::vector<int>& vertices) {
  Eigen::MatrixXd d(static_cast<Eigen::Index>(rows.size()), 3 * static_cast<Eigen::Index>(vertices.size()));
  for (size_t s = 0; s < rows.size(); ++s) {
    const float* x = cache.subject_data(rows[s]);
    for (size_t i = 0; i < vertices.size(); ++i)
      for (int c = 0; c < 3; ++c)
        d(static_cast<Eigen::Index>(s), static_cast<Eigen::Index>(3 * i + c)) =
            static_cast<double>(x[static_cast<size_t>(vertices[i]) * 3 + c]) - mean(vertices[i], c);
  }
  return d;
}

// The first `modes` principal directions of the rows of d (unit, 3 N_w) times their standard deviation,
// through the n x n Gram matrix; signs fixed so that the largest |entry| is positive.
std::vector<Eigen::VectorXd> scaled_principal_modes(Eigen::MatrixXd d, int modes) {
  d.rowwise() -= d.colwise().mean();
  const double n = static_cast<double>(d.rows());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(d * d.transpose() / (n - 1));
  std::vector<Eigen::VectorXd> out;
  for (int k = 0; k < modes && k < d.rows(); ++k) {
    const Eigen::Index col = d.rows() - 1 - k;  // ascending eigenvalues
    const double variance = eig.eigenvalues()[col];
    if (!(variance > 0)) break;
    Eigen::VectorXd v = d.transpose() * eig.eigenvectors().col(col);
    v.normalize();
    Eigen::Index at = 0;
    v.cwiseAbs().maxCoeff(&at);
    if (v[at] < 0) v = -v;
    out.push_back(v * std::sqrt(variance));
  }
  return out;
}

Vertices faded(const Eigen::VectorXd& interleaved, const Eigen::VectorXd& fade) {
  Vertices d(fade.size(), 3);
  for (Eigen::Index i = 0; i < fade.size(); ++i) d.row(i) = interleaved.segment<3>(3 * i).transpose() * fade[i];
  return d;
}

double rms(const Vertices& d) { return std::sqrt(d.rowwise().squaredNorm().mean()); }

RegionPerturbations region_perturbations(const LocalityOptions& o, const std::vector<int>& vertices, const Eigen::VectorXd& fade,
                                         const Eigen::MatrixXd& training, const Vertices& template_vertices, const Vertices& normals,
                                         int region_index) {
  RegionPerturbations p;
  const std::vector<Eigen::VectorXd> modes = scaled_principal_modes(training, o.modes);
  for (const Eigen::VectorXd& m : modes) {
    p.displacements.push_back(faded(m, fade));
    p.displacements.push_back(-p.displacements.back());
  }
  const double target_rms = p.displacements.empty() ? 0.0 : rms(p.displacements.front());
  Vertices points(static_cast<Eigen::Index>(vertices.size()), 3);
  for (size_t i = 0; i < vertices.size(); ++i) points.row(static_cast<Eigen::Index>(i)) = template_vertices.row(vertices[i]);
  const Eigen::RowVector3d centroid = points.colwise().mean();
  const double radius = 0.5 * std::sqrt((points.rowwise() - centroid).rowwise().squaredNorm().mean());
  Rng rng = Rng::stream(o.seed, static_cast<std::uint64_t>(region_index));
  for (int b = 0; b < o.bumps && target_rms > 0 && radius > 0; ++b) {
    const Eigen::Index centre = static_cast<Eigen::Index>(rng.below(vertices.size()));
    const double sign = rng.below(2) ? 1.0 : -1.0;
    Vertices d(points.rows(), 3);
    for (Eigen::Index i = 0; i < points.rows(); ++i) {
      const double r2 = (points.row(i) - points.row(centre)).squaredNorm();
      d.row(i) = normals.row(vertices[static_cast<size_t>(i)]) * (sign * std::exp(-0.5 * r2 / (radius * radius)) * fade[i]);
    }
    const double size = rms(d);
    if (size > 0) p.displacements.push_back(d * (target_rms / size));
  }
  return p;
}

Eigen::RowVectorXd column_sd(const Eigen::MatrixXd& codes) {
  const Eigen::MatrixXd centred = codes.rowwise() - codes.colwise().mean();
  return (centred.colwise().squaredNorm() / std::max<double>(1.0, static_cast<double>(codes.rows() - 1))).cwiseSqrt();
}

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
  if (model.manifest.contains("training")) s.arch = model.manifest["training"].value("arch", "");
  s.meshes = std::min<int>(o.meshes, static_cast<int>(test_meshes.size()));
  s.modes = o.modes;
  s.bumps = o.bumps;
  s.fade_hops = o.fade_hops;

  // Codes of the whole test split (their sd is the unit of change) and of the perturbed meshes.
  std::vector<Eigen::MatrixXd> base;
  std::vector<Eigen::RowVectorXd> sd;
  for (const auto& coder : coders) {
    base.push_back(coder->encode(test_meshes));
    sd.push_back(column_sd(base.back()).cwiseMax(1e-12));
  }
  for (size_t k = 0; k < kinds.size(); ++k)
    if (kinds[k] == CodeKind::Mu) {
      const Eigen::MatrixXd zhat = eigenprojection_codes(model, test_meshes, o.threads);
      s.agreement = code_agreement(base[k], zhat, model.region_names, coders[k]->kappa());
      s.smallest_agreement = smallest_correlation(s.agreement);
    }

  const Mesh& tmpl = model.hierarchy.meshes.at(0);
  const Adjacency adjacency = adjacency_from_edges(unique_edges(tmpl.F), tmpl.vertex_count());
  const int regions = static_cast<int>(model.region_names.size()), kappa = coders.front()->kappa();
  result.change.assign(kinds.size(), Eigen::MatrixXd::Zero(regions, regions));
  ProgressBar bar("locality", regions);
  for (int p = 0; p < regions; ++p) {
    const std::vector<int>& vertices = model.local_bases[static_cast<size_t>(p)].vertices;
    const RegionPerturbations perturbations =
        region_perturbations(o, vertices, border_fade(vertices, adjacency, o.fade_hops),
                             region_training_displacements(cache, train.cache_rows, model.mean, vertices), tmpl.V, model.normals, p);
    s.perturbations_per_region = static_cast<int>(perturbations.displacements.size());
    std::vector<Vertices> moved;
    std::vector<int> source;  // test mesh of each moved mesh
    for (int m = 0; m < s.meshes; ++m)
      for (const Vertices& d : perturbations.displacements) {
        Vertices x = test_meshes[static_cast<size_t>(m)];
        for (size_t i = 0; i < vertices.size(); ++i) x.row(vertices[i]) += d.row(static_cast<Eigen::Index>(i));
        moved.push_back(std::move(x));
        source.push_back(m);
      }
    for (size_t k = 0; k < kinds.size(); ++k) {
      const Eigen::MatrixXd codes = coders[k]->encode(moved);
      Eigen::RowVectorXd mean_change = Eigen::RowVectorXd::Zero(codes.cols());
      for (Eigen::Index i = 0; i < codes.rows(); ++i)
        mean_change += (codes.row(i) - base[k].row(source[static_cast<size_t>(i)])).cwiseAbs().cwiseQuotient(sd[k]);
      mean_change /= static_cast<double>(std::max<Eigen::Index>(1, codes.rows()));
      for (int w = 0; w < regions; ++w) result.change[k](p, w) = mean_change.segment(static_cast<Eigen::Index>(w) * kappa, kappa).mean();
    }
    bar.advance();
  }
  bar.finish();
  for (size_t k = 0; k < kinds.size(); ++k) s.codes.push_back(summarise(code_kind_name(kinds[k]), result.change[k], result.regions));
  write_tables(out, result);
  render_figures(out, result);
  s.header = out.header();
  out.commit(s);
  result.folder = out.destination();
  return result;
}

}  // namespace ledvae
