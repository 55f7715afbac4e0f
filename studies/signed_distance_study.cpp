#include "studies/signed_distance_study.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "analysis/core/errors.h"
#include "analysis/core/parallel.h"
#include "analysis/core/random.h"
#include "analysis/geometry/graph.h"
#include "analysis/geometry/laplacian.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/linear_readout.h"
#include "analysis/shape/local_eigenprojection.h"
#include "analysis/shape/model_directory.h"
#include "analysis/stats/moments.h"
#include "analysis/stats/multiplicity.h"
#include "analysis/stats/normality.h"
#include "studies/json_fields.h"
#include "studies/study_data.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

template <class F> void fields(VariantMeasures& v, const F& f) {
  f("variant", v.variant), f("components", v.components), f("shapiro_rejections", v.shapiro_rejections),
      f("shapiro_rejections_q", v.shapiro_rejections_q), f("max_excess_kurtosis", v.max_excess_kurtosis),
      f("mean_abs_excess_kurtosis", v.mean_abs_excess_kurtosis), f("readout_error", v.readout_error),
      f("retest_mean_sd", v.retest_mean_sd), f("retest_max_sd", v.retest_max_sd);
}

template <class F> void fields(SignedDistanceSummary& s, const F& f) {
  f("model", s.model), f("train", s.train), f("test", s.test), f("noise_mm", s.noise_mm), f("noise_units", s.noise_units),
      f("mm_per_unit", s.mm_per_unit), f("pca_readout_error", s.pca_readout_error), f("variants", s.variants);
}

}  // namespace

LEDVAE_JSON_FROM_FIELDS(VariantMeasures)

void to_json(nlohmann::json& j, const SignedDistanceSummary& s) {
  j = s.header;
  fields(for_writing(s), JsonWriter{j});
}

void from_json(const nlohmann::json& j, SignedDistanceSummary& s) {
  s = SignedDistanceSummary();
  s.header = j.get<StudyHeader>();
  fields(s, JsonReader{j});
}

namespace {

// The model's regions, their full eigenbases (K from the region table) and its selection rule.
struct RegionBases {
  std::vector<std::vector<int>> vertices;
  std::vector<Eigenbasis> bases;
  ComponentSelection selection;
};

RegionBases region_bases(const PreparedModel& m, int threads) {
  RegionBases r;
  const nlohmann::json& p = m.manifest.at("parameters");
  r.selection.kappa = p.at("kappa").get<int>();
  r.selection.max_variance = p.at("max_variance").get<bool>();
  r.selection.standardise = p.at("standardise").get<bool>();
  r.selection.remove_first = p.at("remove_first").get<int>();
  const Mesh& t = m.hierarchy.meshes.at(0);
  const Adjacency adjacency = adjacency_from_edges(unique_edges(t.F), t.vertex_count());
  for (const LocalEigenbasis& b : m.local_bases) r.vertices.push_back(b.vertices);
  r.bases.resize(r.vertices.size());
  const nlohmann::json& table = m.manifest.at("regions");
  parallel_for(static_cast<long long>(r.vertices.size()), threads, [&](long long w) {
    const int k = table.at(static_cast<size_t>(w)).at("eigen_k").get<int>();
    r.bases[static_cast<size_t>(w)] = laplacian_eigenbasis(kirchhoff_laplacian(r.vertices[static_cast<size_t>(w)], adjacency), k);
  });
  return r;
}

// Displacements from the training mean of one split, one mesh per row (n x 3N).
Eigen::MatrixXd split_displacements(const ModelDirectory& dir, const PreparedModel& m, const std::string& part) {
  const SplitSubjects s = dir.split(part);
  const CoordinateCache cache(dir.coordinates_file());
  Eigen::MatrixXd d(static_cast<Eigen::Index>(s.cache_rows.size()), 3 * m.mean.rows());
  for (size_t i = 0; i < s.cache_rows.size(); ++i) {
    const Vertices v = cache.subject(s.cache_rows[i]) - m.mean;
    d.row(static_cast<Eigen::Index>(i)) = Eigen::Map<const Eigen::RowVectorXd>(v.data(), v.size());
  }
  return d;
}

Vertices as_vertices(const Eigen::MatrixXd& shapes, Eigen::Index row) {
  return Eigen::Map<const Vertices>(shapes.row(row).eval().data(), shapes.cols() / 3, 3);
}

Eigen::MatrixXd projections(const std::vector<LocalEigenbasis>& bases, const Eigen::MatrixXd& shapes, const Vertices& normals,
                            SignedDistance variant, int threads) {
  Eigen::Index size = 0;
  for (const LocalEigenbasis& b : bases) size += b.basis.cols();
  Eigen::MatrixXd z(shapes.rows(), size);
  parallel_for(shapes.rows(), threads, [&](long long i) {
    z.row(i) = project_all(bases, displacement_field(as_vertices(shapes, i), normals, variant)).transpose();
  });
  return z;
}

// The test shapes with seeded Gaussian noise on every coordinate (stream i for mesh i).
Eigen::MatrixXd with_noise(const Eigen::MatrixXd& shapes, double sd, std::uint64_t seed) {
  Eigen::MatrixXd noisy = shapes;
  for (Eigen::Index i = 0; i < noisy.rows(); ++i) {
    Rng rng = Rng::stream(seed, static_cast<std::uint64_t>(i));
    for (Eigen::Index c = 0; c < noisy.cols(); ++c) noisy(i, c) += sd * rng.normal();
  }
  return noisy;
}

struct ComponentRow {
  std::string region;
  int rank = 0, channel = 0, eigen_index = 0;
  double shapiro_p = 1, shapiro_q = 1, excess_kurtosis = 0, retest_mean = 0;
};

struct StudyData {
  const PreparedModel& model;
  const RegionBases& regions;
  Eigen::MatrixXd train, test, noisy_test;
};

VariantMeasures measure_variant(const StudyData& d, SignedDistance variant, int threads, std::vector<ComponentRow>& rows) {
  LocalEigenbasisFitter fitter(d.regions.vertices, d.regions.bases, d.model.normals, variant);
  for (Eigen::Index i = 0; i < d.train.rows(); ++i) fitter.add(as_vertices(d.train, i));
  const std::vector<LocalEigenbasis> bases = fitter.finish(d.regions.selection, d.model.region_names);
  const Eigen::MatrixXd z_train = projections(bases, d.train, d.model.normals, variant, threads);
  const Eigen::MatrixXd z_test = projections(bases, d.test, d.model.normals, variant, threads);
  const Eigen::MatrixXd shift = (projections(bases, d.noisy_test, d.model.normals, variant, threads) - z_test).cwiseAbs();
  VariantMeasures v;
  v.variant = signed_distance_name(variant);
  v.components = static_cast<int>(z_train.cols());
  Eigen::VectorXd p(z_train.cols());
  const size_t first = rows.size();
  for (Eigen::Index c = 0; c < z_train.cols(); ++c) {
    const size_t region = static_cast<size_t>(c) / static_cast<size_t>(d.regions.selection.kappa);
    const int rank = static_cast<int>(c) % d.regions.selection.kappa;
    ComponentRow row;
    row.region = d.model.region_names[region];
    row.rank = rank + 1;
    row.channel = component_channel(bases[region], rank);
    row.eigen_index = bases[region].selected[static_cast<size_t>(rank)];
    row.shapiro_p = p[c] = shapiro_wilk(z_train.col(c)).p_value;
    row.excess_kurtosis = moments(z_train.col(c)).excess_kurtosis;
    row.retest_mean = shift.col(c).mean();
    v.shapiro_rejections += row.shapiro_p < 0.05;
    v.max_excess_kurtosis = std::max(v.max_excess_kurtosis, row.excess_kurtosis);
    v.mean_abs_excess_kurtosis += std::abs(row.excess_kurtosis) / static_cast<double>(z_train.cols());
    rows.push_back(row);
  }
  const Eigen::VectorXd q = adjust_p_values(p, Adjustment::BenjaminiHochberg);
  for (Eigen::Index c = 0; c < q.size(); ++c) {
    rows[first + static_cast<size_t>(c)].shapiro_q = q[c];
    v.shapiro_rejections_q += q[c] < 0.05;
  }
  v.readout_error = linear_readout(z_train, d.train, z_test, d.test).relative;
  v.retest_mean_sd = shift.mean();
  v.retest_max_sd = shift.maxCoeff();
  return v;
}

void write_tables(const StudyOutput& out, const SignedDistanceSummary& s, const std::vector<ComponentRow>& rows) {
  std::vector<std::vector<std::string>> variants;
  for (const VariantMeasures& v : s.variants)
    variants.push_back({v.variant, std::to_string(v.components), std::to_string(v.shapiro_rejections),
                        std::to_string(v.shapiro_rejections_q), format_number(v.max_excess_kurtosis),
                        format_number(v.mean_abs_excess_kurtosis), format_number(v.readout_error),
                        format_number(s.pca_readout_error), format_number(v.retest_mean_sd), format_number(v.retest_max_sd)});
  out.write_csv("results.csv",
                {"variant", "components", "shapiro_p_below_0.05", "shapiro_q_below_0.05", "max_excess_kurtosis",
                 "mean_abs_excess_kurtosis", "readout_error", "pca_readout_error", "retest_mean_sd", "retest_max_sd"},
                variants);
  std::vector<std::vector<std::string>> components;
  size_t at = 0;
  for (const VariantMeasures& v : s.variants)
    for (int c = 0; c < v.components; ++c, ++at) {
      const ComponentRow& r = rows[at];
      components.push_back({v.variant, r.region, std::to_string(r.rank), std::string(1, "xyz"[r.channel]),
                            std::to_string(r.eigen_index), format_number(r.shapiro_p), format_number(r.shapiro_q),
                            format_number(r.excess_kurtosis), format_number(r.retest_mean)});
    }
  out.write_csv("components.csv",
                {"variant", "region", "rank", "channel", "eigenvalue_index", "shapiro_p", "shapiro_q", "excess_kurtosis",
                 "retest_mean_sd"},
                components);
}

}  // namespace

SignedDistanceStudyResult run_signed_distance_study(const SignedDistanceStudyOptions& o, const Progress& progress) {
  const int threads = resolve_threads(o.threads);
  if (o.variants.empty()) throw UsageError("--variants: give at least one of norm, normal, xyz");
  if (!(o.noise_mm >= 0)) throw UsageError("--noise-mm must be non-negative");
  const ModelDirectory dir(o.model_dir);
  const PreparedModel model = read_prepared_model(dir);
  SignedDistanceSummary summary;
  summary.mm_per_unit = resolve_mm_per_unit(o.mm_per_unit, model.manifest, o.model_dir.string());
  StudyOutput out(o.out, o.force, StudyKind::SignedDistance, o.command_line);
  progress.step("eigenbases of " + std::to_string(model.local_bases.size()) + " regions");
  const RegionBases regions = region_bases(model, threads);
  progress.step("reading the training and test meshes");
  StudyData data{model, regions, split_displacements(dir, model, "train"), split_displacements(dir, model, "test"), {}};
  summary.noise_mm = o.noise_mm;
  summary.noise_units = o.noise_mm / summary.mm_per_unit;
  data.noisy_test = with_noise(data.test, summary.noise_units, o.seed);
  summary.model = fs::absolute(o.model_dir).lexically_normal().string();
  summary.train = static_cast<int>(data.train.rows());
  summary.test = static_cast<int>(data.test.rows());
  std::vector<ComponentRow> rows;
  for (SignedDistance variant : o.variants) {
    progress.step(std::string("variant ") + signed_distance_name(variant));
    summary.variants.push_back(measure_variant(data, variant, threads, rows));
  }
  progress.step("PCA reference");
  const PrincipalScores pca = principal_scores(data.train, data.test, summary.variants.front().components);
  summary.pca_readout_error = linear_readout(pca.train, data.train, pca.test, data.test).relative;
  write_tables(out, summary, rows);
  summary.header = out.header();
  out.commit(summary);
  return {out.destination(), summary};
}

}  // namespace ledvae
