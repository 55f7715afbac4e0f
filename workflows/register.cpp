#include "workflows/register.h"
#include "analysis/core/interruption.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/parallel.h"
#include "analysis/core/process_group.h"
#include "analysis/core/progress.h"
#include "analysis/geometry/alignment.h"
#include "analysis/io/csv.h"
#include "analysis/io/mesh_io.h"
#include "analysis/shape/model_directory.h"
#include "encoder/trained_model.h"
#include "workflows/loaded_model.h"
#include "workflows/scan_screening.h"
#include "workflows/shape_coder.h"

namespace ledvae {

namespace fs = std::filesystem;

Eigen::VectorXd correspondence_errors(const Vertices& fitted, const Vertices& truth, const std::vector<bool>& fit_on) {
  if (fitted.rows() != truth.rows()) throw InputError("correspondence error: the meshes have different vertex counts");
  Alignment fit;
  if (fit_on.empty()) {
    fit = procrustes(fitted, truth, false);
  } else {
    std::vector<Eigen::Index> rows;
    for (Eigen::Index i = 0; i < fitted.rows(); ++i)
      if (fit_on[static_cast<size_t>(i)]) rows.push_back(i);
    if (rows.size() < 3) throw InputError("correspondence error: fewer than 3 vertices to fit on");
    fit = procrustes(fitted(rows, Eigen::all), truth(rows, Eigen::all), false);
  }
  return (apply_alignment(fit, fitted) - truth).rowwise().norm();
}

std::vector<bool> read_vertex_mask(const std::filesystem::path& file, int vertex_count) {
  const CsvTable t = read_csv(file);
  const int vertex = t.column("vertex"), supported = t.find_column("supported");
  std::vector<bool> mask(static_cast<size_t>(vertex_count), false);
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const double v = t.number(r, vertex);
    if (v != std::floor(v) || v < 0 || v >= vertex_count)
      throw InputError(file.string() + ": line " + std::to_string(t.line_numbers[r]) + ": vertex " + t.rows[r][static_cast<size_t>(vertex)] +
                       " is not a vertex of the template (0-based, below " + std::to_string(vertex_count) + ")");
    if (supported < 0 || t.number(r, supported) != 0) mask[static_cast<size_t>(v)] = true;
  }
  if (std::count(mask.begin(), mask.end(), true) < 3) throw InputError(file.string() + ": fewer than 3 vertices selected");
  return mask;
}

double correspondence_error(const Vertices& fitted, const Vertices& truth, const std::vector<bool>& only) {
  return masked_mean(correspondence_errors(fitted, truth), only);
}

Eigen::VectorXd landmark_errors(const Vertices& mesh, const LandmarkPairs& pairs, bool with_scale) {
  check_landmark_pairs(pairs);
  Vertices on_mesh(pairs.scan_points.rows(), 3);
  for (Eigen::Index k = 0; k < on_mesh.rows(); ++k) on_mesh.row(k) = mesh.row(pairs.template_vertices[static_cast<size_t>(k)]);
  const Vertices aligned = apply_alignment(procrustes(on_mesh, pairs.scan_points, with_scale), on_mesh);
  return (aligned - pairs.scan_points).rowwise().norm();
}

namespace {

std::string fixed(double value, int digits = 4) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, value);
  return text;
}

struct Row {
  std::string subject, file;
  RegistrationQuality quality;
  double seconds = 0;
  double truth_error = -1, supported_truth_error = -1, code_error = -1, landmark_distance = -1;
  double landmark_error = -1, mean_shape_landmark_error = -1;
  std::vector<std::string> landmark_names;
  Eigen::VectorXd registered_landmark_errors, mean_shape_landmark_errors;  // scan units (mm when known)
  std::string warnings;
  Eigen::VectorXd truth_errors;  // per template vertex (--truth), summed over the scans in order
  bool flagged = false;          // a poor-fit warning
};

}  // namespace

struct ScanRegistrar::Impl {
  RegisterOptions options;
  RegistrationModel registration;
  RegistrationOptions fit;
  std::unique_ptr<LoadedModel> owned;             // the model, when the registrar loaded it itself
  std::shared_ptr<const TrainedModel> trained;    // keeps the generator alive
  const ShapeCoder* eigenprojections = nullptr;   // codes of the registered and true meshes (--truth)
  double mm_per_unit = 0;                         // 0: unknown
  std::string unit = "units";
  bool procrustes_frame = false;                  // prepare --align-training procrustes
  std::optional<TemplateLandmarks> template_landmarks;
  double scan_to_model = 1;                       // --scan-mm-per-unit / the model's mm per unit
  std::vector<std::pair<std::string, std::vector<int>>> region_vertices;  // per region, its template vertices
};

namespace {
void check_register_options(const RegisterOptions& o) {
  if (o.noise_mm <= 0) throw UsageError("--noise-mm must be positive");
  if (o.max_distance_mm <= 0) throw UsageError("--max-distance-mm must be positive");
  if (o.fit.prior_weight < 0) throw UsageError("--prior-weight must not be negative");
  if (o.fit.prior_iterations < 1) throw UsageError("--prior-iterations must be at least 1");
  for (const double value : o.fit.nicp.stiffness)
    if (!(value > 0)) throw UsageError("--stiffness: every value must be positive");
  if (o.fit.nicp.stiffness.empty()) throw UsageError("--stiffness needs at least one value");
  for (const auto* list : {&o.feature_radii_mm, &o.feature_search_mm, &o.fit.feature.smoothness}) {
    if (list->empty()) throw UsageError("--feature-radii-mm, --feature-search-mm and --feature-smoothness need at least one value");
    for (const double value : *list)
      if (!(value > 0)) throw UsageError("--feature-radii-mm, --feature-search-mm and --feature-smoothness: every value must be positive");
  }
  if (o.feature_search_mm.size() != o.fit.feature.smoothness.size())
    throw UsageError("--feature-smoothness needs one value per --feature-search-mm radius");
  if (!(o.fit.feature.temperature > 0)) throw UsageError("--feature-temperature must be positive");
  if (o.fit.scan_points < 100) throw UsageError("--scan-points must be at least 100");
  if (!o.truth_vertices.empty() && o.truth.empty()) throw UsageError("--truth-vertices is used with --truth");
  if (!o.template_landmarks.empty() && o.landmarks.empty() && o.evaluate_landmarks.empty())
    throw UsageError("--template-landmarks is used with --landmarks or --evaluate-landmarks");
}
}  // namespace

ScanRegistrar::ScanRegistrar(const RegisterOptions& o) : impl_(std::make_unique<Impl>()) {
  check_register_options(o);
  impl_->owned = std::make_unique<LoadedModel>(o.model_dir, o.device, o.threads);
  set_up(o, *impl_->owned);
}

ScanRegistrar::ScanRegistrar(const RegisterOptions& o, const LoadedModel& model) : impl_(std::make_unique<Impl>()) {
  check_register_options(o);
  set_up(o, model);
}

void ScanRegistrar::set_up(const RegisterOptions& given, const LoadedModel& model) {
  RegisterOptions o = given;
  o.model_dir = model.dir();
  o.device = model.device();
  o.threads = model.threads();
  Impl& m = *impl_;
  m.options = o;
  m.eigenprojections = &model.coder(CodeKind::Eigenprojection);
  m.registration.template_mesh = Mesh{m.eigenprojections->mean_shape(), m.eigenprojections->template_mesh().F, {}};
  const ModelDirectory dir(o.model_dir);
  if (model.trained()) {
    m.trained = model.network();
    const TrainedModel* trained = m.trained.get();
    m.registration.latent_size = trained->latent_size();
    m.registration.generator = [trained](const Eigen::MatrixXd& codes) { return trained->generate(codes); };
  }
  if (o.fit.stages != FitStages::NicpOnly && !m.registration.generator)
    throw UsageError(o.model_dir.string() + " is prepared but not trained: --fit " + fit_stages_name(o.fit.stages) +
                     " fits the trained generator (ledvae train), or use --fit nicp");
  const nlohmann::json& manifest = model.manifest();
  m.procrustes_frame = model_alignment(manifest) == AlignMode::Rigid;
  const DistanceUnit unit = distance_unit(o.mm_per_unit, manifest, o.model_dir.string());
  m.unit = unit.name;
  if (unit.known()) m.mm_per_unit = unit.mm_per_unit;
  else
    std::fprintf(stderr, "register: warning: the model does not record its unit (prepare --mm-per-unit); --noise-mm, "
                         "--max-distance-mm and the flags are taken as model units\n");
  const int vertices = static_cast<int>(m.registration.template_mesh.V.rows());
  if (!o.template_landmarks.empty()) m.template_landmarks = read_template_landmarks(o.template_landmarks, vertices);
  else if (fs::exists(dir.landmarks_file())) m.template_landmarks = read_template_landmarks(dir.landmarks_file(), vertices);
  if (o.scan_mm_per_unit) {
    if (!(*o.scan_mm_per_unit > 0)) throw UsageError("--scan-mm-per-unit must be positive");
    if (!unit.known())
      throw UsageError("--scan-mm-per-unit needs a model that records its unit (prepare --mm-per-unit, or register --mm-per-unit)");
    m.scan_to_model = *o.scan_mm_per_unit / m.mm_per_unit;
  }
  m.fit = o.fit;
  m.fit.noise = o.noise_mm / mm_per_unit();
  m.fit.max_distance = o.max_distance_mm / mm_per_unit();
  if (!o.fit_regions.empty()) m.fit.trusted_vertices = m.eigenprojections->vertices_of_regions(o.fit_regions);
  m.fit.feature.radii.clear();
  m.fit.feature.search_radii.clear();
  for (const double r : o.feature_radii_mm) m.fit.feature.radii.push_back(r / mm_per_unit());
  for (const double r : o.feature_search_mm) m.fit.feature.search_radii.push_back(r / mm_per_unit());
  m.fit.threads = resolve_threads(o.threads);
  for (const std::string& name : m.eigenprojections->region_names()) {
    const std::vector<bool> inside = m.eigenprojections->vertices_of_regions({name});
    std::vector<int> list;
    for (size_t v = 0; v < inside.size(); ++v)
      if (inside[v]) list.push_back(static_cast<int>(v));
    m.region_vertices.emplace_back(name, std::move(list));
  }
}

ScanRegistrar::~ScanRegistrar() = default;

double ScanRegistrar::scan_to_model_units() const { return impl_->scan_to_model; }
bool ScanRegistrar::fits_scale() const { return impl_->fit.fit_scale; }

double ScanRegistrar::mm_per_unit() const { return impl_->mm_per_unit > 0 ? impl_->mm_per_unit : 1.0; }
const std::string& ScanRegistrar::unit() const { return impl_->unit; }
const ShapeCoder& ScanRegistrar::eigenprojections() const { return *impl_->eigenprojections; }
const Vertices& ScanRegistrar::mean_shape() const { return impl_->registration.template_mesh.V; }

LandmarkPairs ScanRegistrar::pair_with_template(const ScanLandmarks& landmarks) const {
  require_template_landmarks();
  return pair_landmarks(*impl_->template_landmarks, landmarks);
}

void ScanRegistrar::require_template_landmarks() const {
  if (!impl_->template_landmarks)
    throw UsageError("--landmarks and --evaluate-landmarks need template landmarks: prepare --template-landmarks or register --template-landmarks");
}

Alignment ScanRegistrar::model_frame_of(const Vertices& mesh) const {
  return procrustes(mesh, impl_->registration.template_mesh.V, false);
}

Vertices ScanRegistrar::in_model_frame(const Vertices& mesh) const {
  if (!impl_->procrustes_frame) return mesh;
  return apply_alignment(model_frame_of(mesh), mesh);
}

ScanRegistrar::Result ScanRegistrar::register_file(const fs::path& file, const ScanLandmarks* landmarks) const {
  return register_surface(read_scan(file), file.string(), landmarks);
}

ScanRegistrar::Result ScanRegistrar::register_mesh(const Mesh& scan, const std::string& name, const ScanLandmarks* landmarks) const {
  return register_surface(scan_surface(scan, name), name, landmarks);
}

RegistrationQuality ScanRegistrar::quality(const Result& result) const {
  const Registration& r = result.fit;
  const double unit = mm_per_unit();
  RegistrationQuality q;
  q.scan_vertices = result.scan_vertices;
  q.scale = r.pose.scale;
  q.rigid_residual = r.rigid_residual * unit;
  q.pose_inlier_share = r.inlier_share;
  q.distance_mean = r.distance_mean * unit;
  q.distance_median = r.distance_median * unit;
  q.distance_p95 = r.distance_p95 * unit;
  q.support_share = r.support_share;
  q.warnings = result.warnings;
  q.regions = region_reliability(r, impl_->region_vertices, unit, impl_->options.flag_distance_mm, impl_->options.flag_support);
  return q;
}

ScanRegistrar::Result ScanRegistrar::register_surface(Mesh scan, const std::string& file, const ScanLandmarks* landmarks) const {
  const Impl& m = *impl_;
  const RegisterOptions& o = m.options;
  Result result;
  std::optional<LandmarkPairs> pairs;
  if (landmarks) {
    require_template_landmarks();
    pairs = pair_landmarks(*m.template_landmarks, *landmarks);
    pairs->scan_points *= m.scan_to_model;
    try {
      check_landmark_pairs(*pairs);
    } catch (const InputError& error) {
      throw InputError(file + ": " + error.what());
    }
  }
  scan.V *= m.scan_to_model;
  result.scan_vertices = scan.V.rows();
  const double ratio = vertex_spread(scan.V) / vertex_spread(m.registration.template_mesh.V);
  if (ratio > o.size_limit || ratio < 1.0 / o.size_limit) {
    char text[512];
    std::snprintf(text, sizeof text,
                  ": the scan is %.4g times the size of the model's mean shape; wrong units? (a factor near 1000, "
                  "25.4 or 10 is metres/inches/centimetres against millimetres; give the scan's unit with --scan-mm-per-unit, "
                  "1 for a scan in mm, or rescale it to the model's unit)",
                  ratio);
    throw InputError(file + text);
  }
  result.fit = register_scan(scan, m.registration, m.fit, pairs ? &*pairs : nullptr);
  if (m.procrustes_frame) {
    // The model's frame is its training meshes' Procrustes frame: the registered mesh is put there the
    // same way (its own rigid fit to the mean), so that the scan's pose cannot move its codes.
    const Alignment frame = model_frame_of(result.fit.registered.V);
    result.fit.registered.V = apply_alignment(frame, result.fit.registered.V);
    result.fit.pose = compose(frame, result.fit.pose);
  }
  const Registration& r = result.fit;
  result.scan = Mesh{apply_alignment(r.pose, scan.V), scan.F, {}};
  if (r.inlier_share < o.min_pose_inliers)
    throw InputError(file + ": only " + fixed(100 * r.inlier_share, 1) +
                     " % of the scan matches the model's mean shape in the best pose; not a scan of this anatomy?");
  const double median = r.distance_median * mm_per_unit();
  if (median > o.flag_distance_mm)
    result.warnings.push_back("median surface distance " + fixed(median, 3) + " " + m.unit + " above " + fixed(o.flag_distance_mm, 3));
  if (r.support_share < o.flag_support)
    result.warnings.push_back("only " + fixed(100 * r.support_share, 1) + " % of the template supported by the scan");
  for (const auto& w : result.warnings) std::fprintf(stderr, "register: %s: poor fit: %s\n", file.c_str(), w.c_str());
  return result;
}

namespace {

// Scans registered at once: one per thread (--threads, 0 every core), at most one per scan. Each takes the
// threads left over (at least one) for its own closest-point searches and the generator.
// What became of one scan: its row, or (--skip-bad) the InputError's message.
struct Outcome {
  std::optional<Row> row;
  std::string rejection;
};

// Outcomes as bytes between the ranks of an mpirun job (CBOR: every double exactly, NaN included).
nlohmann::json vector_json(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
Eigen::VectorXd json_vector(const nlohmann::json& j) {
  const std::vector<double> v = j.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

std::string serialise_outcomes(const std::vector<Outcome>& outcomes) {
  nlohmann::json all = nlohmann::json::array();
  for (const Outcome& o : outcomes) {
    if (!o.row) {
      all.push_back({{"rejection", o.rejection}});
      continue;
    }
    const Row& r = *o.row;
    const RegistrationQuality& q = r.quality;
    nlohmann::json regions = nlohmann::json::array();
    for (const RegionReliability& g : q.regions) regions.push_back({g.region, g.vertices, g.support_share, g.distance_median, g.reliable});
    all.push_back({{"subject", r.subject}, {"file", r.file}, {"seconds", r.seconds},
                   {"quality", {q.scan_vertices, q.scale, q.rigid_residual, q.pose_inlier_share, q.distance_mean, q.distance_median,
                                q.distance_p95, q.support_share}},
                   {"quality_warnings", q.warnings}, {"regions", regions},
                   {"errors", {r.truth_error, r.supported_truth_error, r.code_error, r.landmark_distance, r.landmark_error,
                               r.mean_shape_landmark_error}},
                   {"landmark_names", r.landmark_names}, {"registered_landmark_errors", vector_json(r.registered_landmark_errors)},
                   {"mean_shape_landmark_errors", vector_json(r.mean_shape_landmark_errors)}, {"warnings", r.warnings},
                   {"truth_errors", vector_json(r.truth_errors)}, {"flagged", r.flagged}});
  }
  const std::vector<std::uint8_t> bytes = nlohmann::json::to_cbor(all);
  return std::string(bytes.begin(), bytes.end());
}

std::vector<Outcome> deserialise_outcomes(const std::string& bytes) {
  const nlohmann::json all = nlohmann::json::from_cbor(bytes);
  std::vector<Outcome> outcomes;
  for (const nlohmann::json& j : all) {
    Outcome o;
    if (j.contains("rejection")) {
      o.rejection = j.at("rejection").get<std::string>();
      outcomes.push_back(std::move(o));
      continue;
    }
    Row r;
    r.subject = j.at("subject").get<std::string>();
    r.file = j.at("file").get<std::string>();
    r.seconds = j.at("seconds").get<double>();
    const nlohmann::json& q = j.at("quality");
    r.quality.scan_vertices = q[0].get<long long>();
    r.quality.scale = q[1]; r.quality.rigid_residual = q[2]; r.quality.pose_inlier_share = q[3]; r.quality.distance_mean = q[4];
    r.quality.distance_median = q[5]; r.quality.distance_p95 = q[6]; r.quality.support_share = q[7];
    r.quality.warnings = j.at("quality_warnings").get<std::vector<std::string>>();
    for (const nlohmann::json& g : j.at("regions"))
      r.quality.regions.push_back({g[0].get<std::string>(), g[1].get<int>(), g[2].get<double>(), g[3].get<double>(), g[4].get<bool>()});
    const nlohmann::json& e = j.at("errors");
    r.truth_error = e[0]; r.supported_truth_error = e[1]; r.code_error = e[2]; r.landmark_distance = e[3]; r.landmark_error = e[4];
    r.mean_shape_landmark_error = e[5];
    r.landmark_names = j.at("landmark_names").get<std::vector<std::string>>();
    r.registered_landmark_errors = json_vector(j.at("registered_landmark_errors"));
    r.mean_shape_landmark_errors = json_vector(j.at("mean_shape_landmark_errors"));
    r.warnings = j.at("warnings").get<std::string>();
    r.truth_errors = json_vector(j.at("truth_errors"));
    r.flagged = j.at("flagged").get<bool>();
    o.row = std::move(r);
    outcomes.push_back(std::move(o));
  }
  return outcomes;
}

// Under mpirun the scans are dealt in rounds: each rank registers `at_once` consecutive scans of a round
// (rank order), writes their meshes into rank 0's staged folder (on a file system every rank sees) and
// sends rank 0 their rows, which takes them in scan order: the files one process writes, byte for byte.
std::pair<size_t, size_t> share_of_round(size_t round, size_t at_once, int rank, size_t n) {
  const size_t first = std::min(n, round + static_cast<size_t>(rank) * at_once);
  return {first, std::min(n, first + at_once)};
}

int scans_at_once(const RegisterOptions& o, size_t scans) {
  return static_cast<int>(std::max<size_t>(1, std::min<size_t>(static_cast<size_t>(resolve_threads(o.threads)), scans)));
}

RegisterOptions with_threads_per_scan(RegisterOptions o) {
  const int threads = resolve_threads(o.threads);
  o.threads = std::max(1, threads / scans_at_once(o, o.scans.entries.size()));
  return o;
}

}  // namespace

RegisterReport register_scans(const RegisterOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const ScanRegistrar registrar(with_threads_per_scan(o));
  const double unit = registrar.mm_per_unit();
  RegisterReport report;
  report.unit = registrar.unit();

  std::map<std::string, ScanLandmarks> landmarks;
  if (!o.landmarks.empty()) {
    landmarks = read_scan_landmarks(o.landmarks);
    if (landmarks.count("") && o.scans.entries.size() > 1)
      throw UsageError("--landmarks " + o.landmarks.string() + " has no subject column; for " + std::to_string(o.scans.entries.size()) +
                       " scans it needs the columns subject,name,x,y,z");
    registrar.require_template_landmarks();
  }
  std::map<std::string, ScanLandmarks> evaluation;
  if (!o.evaluate_landmarks.empty()) {
    evaluation = read_scan_landmarks(o.evaluate_landmarks);
    if (evaluation.count("") && o.scans.entries.size() > 1)
      throw UsageError("--evaluate-landmarks " + o.evaluate_landmarks.string() + " has no subject column; for " +
                       std::to_string(o.scans.entries.size()) + " scans it needs the columns subject,name,x,y,z");
    registrar.require_template_landmarks();
  }
  auto find_landmarks = [](const std::map<std::string, ScanLandmarks>& all, const DatasetEntry& e) -> const ScanLandmarks* {
    if (all.empty()) return nullptr;
    if (all.count("")) return &all.at("");
    const auto it = all.find(e.subject);
    return it == all.end() ? nullptr : &it->second;
  };
  auto landmarks_of = [&](const DatasetEntry& e) { return find_landmarks(landmarks, e); };

  const ProcessGroup& group = ProcessGroup::world();
  std::unique_ptr<StagedDirectory> staged;
  fs::path staging;
  if (group.rank() == 0) {
    staged = std::make_unique<StagedDirectory>(o.out, o.force);
    staging = staged->path();
    for (int to = 1; to < group.size(); ++to) group.send(to, staging.string(), ", sending the output folder");
  } else {
    staging = group.receive(0, ", waiting for rank 0's output folder");
  }
  std::vector<Row> rows;
  Eigen::VectorXd truth_error_sum, truth_error_max;  // per template vertex, over the scans (--truth)
  const std::vector<bool> truth_mask =
      o.truth_vertices.empty() ? std::vector<bool>() : read_vertex_mask(o.truth_vertices, static_cast<int>(registrar.mean_shape().rows()));
  std::vector<std::pair<const DatasetEntry*, std::string>> rejected;
  // One scan: registered, measured and its meshes written (each scan its own files, so scans can run at once).
  const auto register_one = [&](const DatasetEntry& e) {
    const auto scan_start = std::chrono::steady_clock::now();
    throw_if_interrupted();
    const ScanLandmarks* own_landmarks = landmarks_of(e);
    const ScanRegistrar::Result registered = registrar.register_file(e.file, own_landmarks);
    const Registration& r = registered.fit;
    Row row;
    if (!landmarks.empty() && !own_landmarks) row.warnings = "no landmarks for this subject: pose searched";
    row.landmark_distance = r.landmark_distance < 0 ? -1 : r.landmark_distance * unit;
    row.subject = e.subject;
    row.file = e.relative;
    row.quality = registrar.quality(registered);
    if (const ScanLandmarks* annotated = find_landmarks(evaluation, e)) {
      LandmarkPairs pairs = registrar.pair_with_template(*annotated);
      pairs.scan_points = apply_alignment(r.pose, pairs.scan_points * registrar.scan_to_model_units());  // the model's frame and unit
      try {
        // In the scan's own size: a similarity pose (--scale fit) scaled the scan by pose.scale.
        row.registered_landmark_errors = landmark_errors(r.registered.V, pairs) * unit / r.pose.scale;
        // The baseline at its best: the untouched mean shape fitted to the landmarks with a size of its own
        // when the pose fitted one, so that it does not depend on the registration.
        row.mean_shape_landmark_errors = landmark_errors(registrar.mean_shape(), pairs, registrar.fits_scale()) * unit / r.pose.scale;
      } catch (const InputError& error) {
        throw InputError(o.evaluate_landmarks.string() + ", " + e.subject + ": " + error.what());
      }
      row.landmark_names = pairs.names;
      row.landmark_error = row.registered_landmark_errors.mean();
      row.mean_shape_landmark_error = row.mean_shape_landmark_errors.mean();
    } else if (!evaluation.empty()) {
      row.warnings += (row.warnings.empty() ? "" : "; ") + std::string("no landmarks to evaluate for this subject");
    }
    if (!o.truth.empty()) {
      const Vertices truth = read_mesh(o.truth / (e.subject + ".ply")).V;
      // The truth keeps the scan's size; a similarity pose (--scale fit) scaled the registered mesh to the model's.
      const Vertices registered_at_scan_size = r.registered.V / r.pose.scale;
      row.truth_errors = correspondence_errors(registered_at_scan_size, truth, truth_mask) * unit;
      row.truth_error = masked_mean(row.truth_errors, truth_mask);
      std::vector<bool> supported_known = r.supported;
      for (size_t i = 0; i < truth_mask.size(); ++i) supported_known[i] = supported_known[i] && truth_mask[i];
      row.supported_truth_error = masked_mean(row.truth_errors, supported_known);
      const Eigen::MatrixXd codes =
          registrar.eigenprojections().encode({r.registered.V, registrar.in_model_frame(truth * r.pose.scale)});
      row.code_error = (codes.row(0) - codes.row(1)).cwiseAbs().mean();
    }
    write_ply(staging / (e.subject + ".ply"), r.registered);
    PlyWriteOptions fit_options;
    Eigen::VectorXd supported(r.distance.size());
    for (Eigen::Index i = 0; i < supported.size(); ++i) supported[i] = r.supported[static_cast<size_t>(i)] ? 1 : 0;
    fit_options.scalars = {{"fit_distance", r.distance * unit}, {"supported", supported}};
    write_ply(staging / (e.subject + "_fit.ply"), r.registered, fit_options);
    if (o.write_posed_scans) write_ply(staging / (e.subject + "_scan.ply"), registered.scan);
    row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - scan_start).count();
    for (const auto& w : registered.warnings) row.warnings += (row.warnings.empty() ? "" : "; ") + w;
    row.flagged = !registered.warnings.empty();
    return row;
  };
  // Rank 0 takes each scan's outcome in scan order (the per-vertex truth errors folded into their sum and maximum).
  std::unique_ptr<ProgressBar> progress;
  const auto absorb = [&](Outcome& outcome, size_t scan) {
    if (!outcome.row) {
      rejected.emplace_back(&o.scans.entries[scan], outcome.rejection);
      std::fprintf(stderr, "register: rejected %s\n", outcome.rejection.c_str());
    } else {
      Row& row = *outcome.row;
      if (row.truth_errors.size() > 0) {
        if (truth_error_sum.size() == 0) truth_error_sum = truth_error_max = Eigen::VectorXd::Zero(row.truth_errors.size());
        truth_error_sum += row.truth_errors;
        truth_error_max = truth_error_max.cwiseMax(row.truth_errors);
        row.truth_errors.resize(0);
      }
      report.flagged += row.flagged;
      rows.push_back(std::move(row));
    }
    progress->advance();
  };
  // A batch of scans at once, one per thread; the outcomes are then taken in scan order, so that the files
  // and tables depend neither on the number of threads nor on the number of ranks.
  const size_t n = o.scans.entries.size(), at_once = static_cast<size_t>(scans_at_once(o, n));
  const size_t per_round = at_once * static_cast<size_t>(group.size());
  if (group.rank() == 0) progress = std::make_unique<ProgressBar>("register", static_cast<long long>(n));
  for (size_t round = 0; round < n; round += per_round) {
    const auto [begin, end] = share_of_round(round, at_once, group.rank(), n);
    std::vector<Outcome> mine(end - begin);
    try {
      parallel_for(static_cast<long long>(mine.size()), static_cast<int>(mine.size()), [&](long long k) {
        try {
          mine[static_cast<size_t>(k)].row = register_one(o.scans.entries[begin + static_cast<size_t>(k)]);
        } catch (const InputError& error) {
          if (!o.skip_bad) throw;
          mine[static_cast<size_t>(k)].rejection = error.what();
        }
      });
    } catch (const Interrupted& stop) {
      throw Interrupted(stop.signal(), "interrupted by " + signal_name(stop.signal()) + " at scan " + std::to_string(begin + 1) + " of " +
                                           std::to_string(n) + " (" + o.scans.entries[begin].relative + "); nothing was written to " +
                                           o.out.string());
    }
    if (group.rank() != 0) {
      if (!mine.empty()) group.send(0, serialise_outcomes(mine), ", sending the rows of scans " + std::to_string(begin + 1) + "-" + std::to_string(end));
      continue;
    }
    for (int from = 0; from < group.size(); ++from) {
      const auto [first, last] = share_of_round(round, at_once, from, n);
      if (first == last) continue;
      std::vector<Outcome> outcomes = from == 0 ? std::move(mine)
                                                : deserialise_outcomes(group.receive(from, ", waiting for the rows of scans " +
                                                                                               std::to_string(first + 1) + "-" + std::to_string(last)));
      for (size_t k = 0; k < outcomes.size(); ++k) absorb(outcomes[k], first + k);
    }
  }
  if (group.rank() != 0) {  // rank 0 writes the tables and commits the folder
    report.rank = group.rank();
    return report;
  }
  progress->finish();
  if (rows.empty()) throw InputError("no scan could be registered (" + std::to_string(rejected.size()) + " rejected)");
  write_file_atomically(staged->path() / "registration.csv", [&](std::ostream& f) {
    const std::string u = report.unit;
    f << "subject,file,scan_vertices,scale,rigid_residual_" << u << ",pose_inlier_share,distance_mean_" << u << ",distance_median_"
      << u << ",distance_p95_" << u << ",support_share,seconds" << (o.truth.empty() ? "" : ",correspondence_error_" + u + ",correspondence_error_supported_" + u + ",code_error_sd")
      << (landmarks.empty() ? "" : ",landmark_distance_" + u)
      << (evaluation.empty() ? "" : ",landmark_error_" + u + ",mean_shape_landmark_error_" + u) << ",warnings\n";
    for (const Row& r : rows) {
      const RegistrationQuality& q = r.quality;
      f << csv_escape(r.subject) << ',' << csv_escape(r.file) << ',' << q.scan_vertices << ',' << fixed(q.scale, 6) << ','
        << fixed(q.rigid_residual) << ',' << fixed(q.pose_inlier_share) << ',' << fixed(q.distance_mean) << ','
        << fixed(q.distance_median) << ',' << fixed(q.distance_p95) << ',' << fixed(q.support_share) << ',' << fixed(r.seconds, 2);
      if (!o.truth.empty()) f << ',' << fixed(r.truth_error) << ',' << fixed(r.supported_truth_error) << ',' << fixed(r.code_error);
      if (!landmarks.empty()) f << ',' << (r.landmark_distance < 0 ? std::string() : fixed(r.landmark_distance));
      if (!evaluation.empty())
        f << ',' << (r.landmark_error < 0 ? std::string() : fixed(r.landmark_error)) << ','
          << (r.mean_shape_landmark_error < 0 ? std::string() : fixed(r.mean_shape_landmark_error));
      f << ',' << csv_escape(r.warnings) << '\n';
    }
  });
  write_file_atomically(staged->path() / "regions.csv", [&](std::ostream& f) {
    const std::string u = report.unit;
    f << "subject,region,vertices,support_share,distance_median_" << u << ",reliable\n";
    for (const Row& r : rows)
      for (const RegionReliability& g : r.quality.regions)
        f << csv_escape(r.subject) << ',' << csv_escape(g.region) << ',' << g.vertices << ',' << fixed(g.support_share) << ','
          << fixed(g.distance_median) << ',' << (g.reliable ? 1 : 0) << '\n';
  });
  if (truth_error_sum.size() > 0)
    write_file_atomically(staged->path() / "correspondence_error.csv", [&](std::ostream& f) {
      const std::string u = report.unit;
      f << "vertex,mean_error_" << u << ",max_error_" << u << '\n';
      for (Eigen::Index i = 0; i < truth_error_sum.size(); ++i)
        f << i << ',' << fixed(truth_error_sum[i] / static_cast<double>(rows.size())) << ',' << fixed(truth_error_max[i]) << '\n';
    });
  if (!evaluation.empty())
    write_file_atomically(staged->path() / "landmark_errors.csv", [&](std::ostream& f) {
      const std::string u = report.unit;
      f << "subject,landmark,group,registered_" << u << ",mean_shape_" << u << '\n';
      for (const Row& r : rows)
        for (size_t k = 0; k < r.landmark_names.size(); ++k)
          f << csv_escape(r.subject) << ',' << csv_escape(r.landmark_names[k]) << ',' << ibug_landmark_group(r.landmark_names[k]) << ','
            << fixed(r.registered_landmark_errors[static_cast<Eigen::Index>(k)]) << ','
            << fixed(r.mean_shape_landmark_errors[static_cast<Eigen::Index>(k)]) << '\n';
    });
  // The registered meshes as a subjects CSV (`encode --subjects`, `prepare --subjects`), since the folder
  // also holds the <subject>_fit.ply copies.
  write_file_atomically(staged->path() / "subjects.csv", [&](std::ostream& f) {
    f << "subject,file\n";
    for (const Row& r : rows) f << csv_escape(r.subject) << ',' << csv_escape(r.subject + ".ply") << '\n';
  });
  if (!rejected.empty())
    write_file_atomically(staged->path() / "rejected.csv", [&](std::ostream& f) {
      f << "subject,file,reason\n";
      for (const auto& [e, why] : rejected) f << csv_escape(e->subject) << ',' << csv_escape(e->relative) << ',' << csv_escape(why) << '\n';
    });
  staged->commit();
  report.registered = static_cast<int>(rows.size());
  report.rejected = static_cast<int>(rejected.size());
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace ledvae
