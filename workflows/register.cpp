#include "workflows/register.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/parallel.h"
#include "analysis/core/progress.h"
#include "analysis/geometry/alignment.h"
#include "analysis/io/csv.h"
#include "analysis/io/mesh_io.h"
#include "analysis/shape/model_directory.h"
#include "encoder/trained_model.h"
#include "workflows/scan_screening.h"
#include "workflows/shape_coder.h"

namespace ledvae {

namespace fs = std::filesystem;

double correspondence_error(const Vertices& fitted, const Vertices& truth, const std::vector<bool>& only) {
  if (fitted.rows() != truth.rows()) throw InputError("correspondence error: the meshes have different vertex counts");
  const Vertices aligned = apply_alignment(procrustes(fitted, truth, false), fitted);
  return masked_mean((aligned - truth).rowwise().norm(), only);
}

namespace {

std::string fixed(double value, int digits = 4) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, value);
  return text;
}

struct Row {
  std::string subject, file;
  long long scan_vertices = 0;
  double scale = 1, rigid_residual = 0, pose_inliers = 0, mean = 0, median = 0, p95 = 0, support = 0, seconds = 0;
  double truth_error = -1, supported_truth_error = -1, code_error = -1, landmark_distance = -1;
  std::string warnings;
};

}  // namespace

struct ScanRegistrar::Impl {
  RegisterOptions options;
  RegistrationModel registration;
  RegistrationOptions fit;
  std::unique_ptr<TrainedModel> trained;          // keeps the generator alive
  std::unique_ptr<ShapeCoder> eigenprojections;   // codes of the registered and true meshes (--truth)
  double mm_per_unit = 0;                         // 0: unknown
  std::string unit = "units";
  bool procrustes_frame = false;                  // prepare --align-training procrustes
  std::optional<TemplateLandmarks> template_landmarks;
};

ScanRegistrar::ScanRegistrar(const RegisterOptions& o) : impl_(std::make_unique<Impl>()) {
  if (o.noise_mm <= 0) throw UsageError("--noise-mm must be positive");
  if (o.max_distance_mm <= 0) throw UsageError("--max-distance-mm must be positive");
  Impl& m = *impl_;
  m.options = o;
  m.eigenprojections = ShapeCoder::load(o.model_dir, CodeKind::Eigenprojection, o.device, o.threads);
  m.registration.template_mesh = Mesh{m.eigenprojections->mean_shape(), m.eigenprojections->template_mesh().F, {}};
  const ModelDirectory dir(o.model_dir);
  if (fs::exists(dir.weights_file())) {
    m.trained = TrainedModel::load(o.model_dir, o.device, o.threads);
    const TrainedModel* trained = m.trained.get();
    m.registration.latent_size = trained->latent_size();
    m.registration.generator = [trained](const Eigen::MatrixXd& codes) { return trained->generate(codes); };
  }
  if (o.fit.stages != FitStages::NicpOnly && !m.registration.generator)
    throw UsageError(o.model_dir.string() + " is prepared but not trained: --fit " + fit_stages_name(o.fit.stages) +
                     " fits the trained generator (ledvae train), or use --fit nicp");
  const nlohmann::json manifest = dir.read_manifest();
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
  m.fit = o.fit;
  m.fit.noise = o.noise_mm / mm_per_unit();
  m.fit.max_distance = o.max_distance_mm / mm_per_unit();
  m.fit.threads = resolve_threads(o.threads);
}

ScanRegistrar::~ScanRegistrar() = default;

double ScanRegistrar::mm_per_unit() const { return impl_->mm_per_unit > 0 ? impl_->mm_per_unit : 1.0; }
const std::string& ScanRegistrar::unit() const { return impl_->unit; }
const ShapeCoder& ScanRegistrar::eigenprojections() const { return *impl_->eigenprojections; }

void ScanRegistrar::require_template_landmarks() const {
  if (!impl_->template_landmarks)
    throw UsageError("--landmarks needs template landmarks: prepare --template-landmarks or register --template-landmarks");
}

Alignment ScanRegistrar::model_frame_of(const Vertices& mesh) const {
  return procrustes(mesh, impl_->registration.template_mesh.V, false);
}

Vertices ScanRegistrar::in_model_frame(const Vertices& mesh) const {
  if (!impl_->procrustes_frame) return mesh;
  return apply_alignment(model_frame_of(mesh), mesh);
}

ScanRegistrar::Result ScanRegistrar::register_file(const fs::path& file, const ScanLandmarks* landmarks) const {
  const Impl& m = *impl_;
  const RegisterOptions& o = m.options;
  Result result;
  std::optional<LandmarkPairs> pairs;
  if (landmarks) {
    require_template_landmarks();
    pairs = pair_landmarks(*m.template_landmarks, *landmarks);
    try {
      check_landmark_pairs(*pairs);
    } catch (const InputError& error) {
      throw InputError(file.string() + ": " + error.what());
    }
  }
  const Mesh scan = read_scan(file);
  result.scan_vertices = scan.V.rows();
  const double ratio = vertex_spread(scan.V) / vertex_spread(m.registration.template_mesh.V);
  if (ratio > o.size_limit || ratio < 1.0 / o.size_limit) {
    char text[256];
    std::snprintf(text, sizeof text,
                  ": the scan is %.4g times the size of the model's mean shape; wrong units? (a factor near 1000, "
                  "25.4 or 10 is metres/inches/centimetres against millimetres; rescale the scan to the model's unit)",
                  ratio);
    throw InputError(file.string() + text);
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
    throw InputError(file.string() + ": only " + fixed(100 * r.inlier_share, 1) +
                     " % of the scan matches the model's mean shape in the best pose; not a scan of this anatomy?");
  const double median = r.distance_median * mm_per_unit();
  if (median > o.flag_distance_mm)
    result.warnings.push_back("median surface distance " + fixed(median, 3) + " " + m.unit + " above " + fixed(o.flag_distance_mm, 3));
  if (r.support_share < o.flag_support)
    result.warnings.push_back("only " + fixed(100 * r.support_share, 1) + " % of the template supported by the scan");
  for (const auto& w : result.warnings) std::fprintf(stderr, "register: %s: poor fit: %s\n", file.string().c_str(), w.c_str());
  return result;
}

RegisterReport register_scans(const RegisterOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const ScanRegistrar registrar(o);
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
  auto landmarks_of = [&](const DatasetEntry& e) -> const ScanLandmarks* {
    if (landmarks.empty()) return nullptr;
    if (landmarks.count("")) return &landmarks.at("");
    const auto it = landmarks.find(e.subject);
    return it == landmarks.end() ? nullptr : &it->second;
  };

  StagedDirectory staged(o.out, o.force);
  std::vector<Row> rows;
  std::vector<std::pair<const DatasetEntry*, std::string>> rejected;
  ProgressBar progress("register", static_cast<long long>(o.scans.entries.size()));
  for (const DatasetEntry& e : o.scans.entries) {
    const auto scan_start = std::chrono::steady_clock::now();
    try {
      const ScanLandmarks* own_landmarks = landmarks_of(e);
      const ScanRegistrar::Result registered = registrar.register_file(e.file, own_landmarks);
      const Registration& r = registered.fit;
      Row row;
      if (!landmarks.empty() && !own_landmarks) row.warnings = "no landmarks for this subject: pose searched";
      row.landmark_distance = r.landmark_distance < 0 ? -1 : r.landmark_distance * unit;
      row.subject = e.subject;
      row.file = e.relative;
      row.scan_vertices = registered.scan_vertices;
      row.scale = r.pose.scale;
      row.rigid_residual = r.rigid_residual * unit;
      row.pose_inliers = r.inlier_share;
      row.mean = r.distance_mean * unit;
      row.median = r.distance_median * unit;
      row.p95 = r.distance_p95 * unit;
      row.support = r.support_share;
      if (!o.truth.empty()) {
        const Vertices truth = read_mesh(o.truth / (e.subject + ".ply")).V;
        row.truth_error = correspondence_error(r.registered.V, truth) * unit;
        row.supported_truth_error = correspondence_error(r.registered.V, truth, r.supported) * unit;
        const Eigen::MatrixXd codes = registrar.eigenprojections().encode({r.registered.V, registrar.in_model_frame(truth)});
        row.code_error = (codes.row(0) - codes.row(1)).cwiseAbs().mean();
      }
      const fs::path mesh_file = staged.path() / (e.subject + ".ply");
      write_ply(mesh_file, r.registered);
      Mesh fit_mesh = r.registered;
      PlyWriteOptions fit_options;
      Eigen::VectorXd supported(r.distance.size());
      for (Eigen::Index i = 0; i < supported.size(); ++i) supported[i] = r.supported[static_cast<size_t>(i)] ? 1 : 0;
      fit_options.scalars = {{"fit_distance", r.distance * unit}, {"supported", supported}};
      write_ply(staged.path() / (e.subject + "_fit.ply"), fit_mesh, fit_options);
      row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - scan_start).count();
      for (const auto& w : registered.warnings) row.warnings += (row.warnings.empty() ? "" : "; ") + w;
      report.flagged += !registered.warnings.empty();
      rows.push_back(std::move(row));
    } catch (const InputError& error) {
      if (!o.skip_bad) throw;
      rejected.emplace_back(&e, error.what());
      std::fprintf(stderr, "register: rejected %s\n", error.what());
    }
    progress.advance();
  }
  progress.finish();
  if (rows.empty()) throw InputError("no scan could be registered (" + std::to_string(rejected.size()) + " rejected)");
  write_file_atomically(staged.path() / "registration.csv", [&](std::ostream& f) {
    const std::string u = report.unit;
    f << "subject,file,scan_vertices,scale,rigid_residual_" << u << ",pose_inlier_share,distance_mean_" << u << ",distance_median_"
      << u << ",distance_p95_" << u << ",support_share,seconds" << (o.truth.empty() ? "" : ",correspondence_error_" + u + ",correspondence_error_supported_" + u + ",code_error_sd")
      << (landmarks.empty() ? "" : ",landmark_distance_" + u) << ",warnings\n";
    for (const Row& r : rows) {
      f << csv_escape(r.subject) << ',' << csv_escape(r.file) << ',' << r.scan_vertices << ',' << fixed(r.scale, 6) << ','
        << fixed(r.rigid_residual) << ',' << fixed(r.pose_inliers) << ',' << fixed(r.mean) << ',' << fixed(r.median) << ','
        << fixed(r.p95) << ',' << fixed(r.support) << ',' << fixed(r.seconds, 2);
      if (!o.truth.empty()) f << ',' << fixed(r.truth_error) << ',' << fixed(r.supported_truth_error) << ',' << fixed(r.code_error);
      if (!landmarks.empty()) f << ',' << (r.landmark_distance < 0 ? std::string() : fixed(r.landmark_distance));
      f << ',' << csv_escape(r.warnings) << '\n';
    }
  });
  // The registered meshes as a subjects CSV (`encode --subjects`, `prepare --subjects`), since the folder
  // also holds the <subject>_fit.ply copies.
  write_file_atomically(staged.path() / "subjects.csv", [&](std::ostream& f) {
    f << "subject,file\n";
    for (const Row& r : rows) f << csv_escape(r.subject) << ',' << csv_escape(r.subject + ".ply") << '\n';
  });
  if (!rejected.empty())
    write_file_atomically(staged.path() / "rejected.csv", [&](std::ostream& f) {
      f << "subject,file,reason\n";
      for (const auto& [e, why] : rejected) f << csv_escape(e->subject) << ',' << csv_escape(e->relative) << ',' << csv_escape(why) << '\n';
    });
  staged.commit();
  report.registered = static_cast<int>(rows.size());
  report.rejected = static_cast<int>(rejected.size());
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace ledvae
