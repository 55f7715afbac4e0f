// `ledvae register`: raw scans -> meshes in the model's template correspondence and frame
// (analysis/geometry/registration.h), written to a staged output folder: <subject>.ply, <subject>_fit.ply
// (per-vertex fit_distance in mm or model units, supported 0/1), registration.csv (one row per scan),
// regions.csv (per scan and region: support, median distance, reliable 0/1),
// subjects.csv (subject,file of the registered meshes, for `encode --subjects`) and, with --skip-bad,
// rejected.csv. Bad scans are InputErrors naming the file; poor fits are written
// and flagged. Under mpirun the ranks share the scans (register.cpp) and write what one process writes.
#pragma once
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "analysis/shape/dataset.h"
#include "encoder/runtime.h"
#include "workflows/region_reliability.h"
#include "analysis/geometry/registration.h"
#include "analysis/io/landmarks.h"

namespace ledvae {

struct RegisterOptions {
  std::filesystem::path model_dir;
  Dataset scans;
  std::filesystem::path out;           // folder
  RegistrationOptions fit;             // noise in model units (set from noise_mm)
  std::optional<double> mm_per_unit;   // default: the model's; without one, lengths are in model units
  // The scans' (and their landmarks') unit in mm: a camera's mm scans are 1. Default: the model's unit
  // (scans already in model units). Needs a model that knows its unit.
  std::optional<double> scan_mm_per_unit;
  double noise_mm = 0.5;
  // Regions of the model whose vertices the pose and the prior fit match (fit.trusted_vertices); empty: all.
  std::vector<std::string> fit_regions;
  // The feature refinement's descriptor radii and search radii per pass (fit.features), in mm.
  std::vector<double> feature_radii_mm = {4, 8, 16}, feature_search_mm = {8, 5, 3};
  double max_distance_mm = 30;
  double flag_distance_mm = 1.0;       // median surface distance above this is flagged
  double flag_support = 0.6;           // support share below this is flagged
  double size_limit = 4.0;             // a scan whose size is off by more than this factor is refused (units)
  double min_pose_inliers = 0.3;       // refused when fewer of its points match the mean shape after the pose search
  // Optional folder of the true <subject>.ply in correspondence (synthetic tests): adds the
  // correspondence error (mean vertex distance after a rigid Procrustes fit) and the code error (mean
  // |eigenprojection code difference|, in the codes' standard deviations), and correspondence_error.csv:
  // per template vertex the mean and largest of those distances over the scans (a map: render --field).
  std::filesystem::path truth;
  // Optional CSV vertex[,supported] of the template vertices where the truth is known (a transferred
  // population's support.csv): the rigid fit and the errors use only those (supported = 1) vertices.
  std::filesystem::path truth_vertices;
  // Optional landmarks: per-scan points (CSV [subject,]name,x,y,z in the scan's frame and units) matched
  // by name to template vertices (CSV name,vertex; default: the model's, prepare --template-landmarks).
  std::filesystem::path landmarks, template_landmarks;
  // Optional landmarks to measure with, never used by the fit (same CSV or .ljson as `landmarks`): per
  // landmark the distance from the registered mesh's landmark vertex, and from the mean shape's, to the
  // annotated point after a rigid fit of the two point sets (the mean shape's a similarity fit with
  // --scale fit, so that its size is at its best too; registration.csv: landmark_error,
  // mean_shape_landmark_error; landmark_errors.csv: one row per landmark with its iBUG group).
  std::filesystem::path evaluate_landmarks;
  bool skip_bad = false;
  bool write_posed_scans = false;      // also <subject>_scan.ply: the scan as read, moved into the model's frame
  bool force = false;
  Device device = Device::Cpu;
  int threads = 0;
};

struct RegisterReport {
  int rank = 0;  // under mpirun: this process's rank; rank 0 alone writes the tables and reports the counts
  int registered = 0, rejected = 0, flagged = 0;
  double seconds = 0;
  std::string unit = "units";          // "mm" when the model's unit is known
};

RegisterReport register_scans(const RegisterOptions& options);

class LoadedModel;
class ShapeCoder;
struct RegistrationQuality;

// A model directory loaded for registration (mean shape, faces, the generator when trained), and what
// `register` does per scan; `encode --register` and `study profile --register` use it too.
class ScanRegistrar {
 public:
  // UsageError for impossible options (a prior fit of an untrained model); InputError for the model.
  explicit ScanRegistrar(const RegisterOptions& options);
  // The same on a model already loaded (its directory, device and threads replace the options'); `model`
  // must outlive the registrar.
  ScanRegistrar(const RegisterOptions& options, const LoadedModel& model);
  ~ScanRegistrar();
  ScanRegistrar(const ScanRegistrar&) = delete;
  ScanRegistrar& operator=(const ScanRegistrar&) = delete;

  struct Result {
    Registration fit;
    Mesh scan;                          // the scan as read, moved into the model's frame (fit.pose)
    long long scan_vertices = 0;
    std::vector<std::string> warnings;  // poor fit (also printed on stderr)
  };
  // InputError naming the file for a scan that cannot be registered (unreadable, no faces, too few
  // vertices, not a surface, wrong units, not this anatomy).
  // With `landmarks` (the scan's own, by name), the pose starts from them (needs template landmarks).
  Result register_file(const std::filesystem::path& file, const ScanLandmarks* landmarks = nullptr) const;
  // The same for a scan already in memory, in the scans' unit (`name` stands for the file in the errors);
  // InputError for a mesh that is not a surface scan (read_scan's checks, scan_surface).
  Result register_mesh(const Mesh& scan, const std::string& name, const ScanLandmarks* landmarks = nullptr) const;
  // registration.csv's and regions.csv's measures of one result, in mm (or model units).
  RegistrationQuality quality(const Result& result) const;
  // UsageError unless the model or the command gives template landmarks (scan landmarks need them).
  void require_template_landmarks() const;
  // A mesh in template correspondence put in the model's frame as encode --align model does (its rigid
  // fit to the mean shape for a Procrustes-trained model; unchanged otherwise).
  Vertices in_model_frame(const Vertices& mesh) const;
  double mm_per_unit() const;  // 1 when the model does not know its unit
  bool fits_scale() const;     // --scale fit
  // Scan coordinates (and landmarks) times this are in model units (--scan-mm-per-unit).
  double scan_to_model_units() const;
  const std::string& unit() const;  // "mm" or "units"
  const ShapeCoder& eigenprojections() const;
  const Vertices& mean_shape() const;
  // The template landmarks paired with a scan's (UsageError without template landmarks).
  LandmarkPairs pair_with_template(const ScanLandmarks& landmarks) const;

 private:
  Alignment model_frame_of(const Vertices& mesh) const;  // the rigid fit of a mesh to the mean shape
  Result register_surface(Mesh scan, const std::string& name, const ScanLandmarks* landmarks) const;  // a checked scan
  void set_up(const RegisterOptions& options, const LoadedModel& model);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Mean per-vertex distance between two meshes in the same correspondence after a rigid Procrustes fit
// of `fitted` onto `truth` (over all vertices); the mean is over the vertices where `only` holds, if given.
double correspondence_error(const Vertices& fitted, const Vertices& truth, const std::vector<bool>& only = {});
// Per vertex: the distances after a rigid Procrustes fit of `fitted` onto `truth` over the vertices where
// `fit_on` holds (all when empty).
Eigen::VectorXd correspondence_errors(const Vertices& fitted, const Vertices& truth, const std::vector<bool>& fit_on = {});

// One scan's row of registration.csv (the measured columns, lengths in mm or model units) and its rows of
// regions.csv.
struct RegistrationQuality {
  long long scan_vertices = 0;
  double scale = 1, rigid_residual = 0, pose_inlier_share = 0, distance_mean = 0, distance_median = 0, distance_p95 = 0;
  double support_share = 0;
  std::vector<std::string> warnings;  // poor fit
  std::vector<RegionReliability> regions;
};

// A CSV vertex[,supported] as a mask over vertex_count vertices (the listed vertices whose supported is
// not 0). InputError naming the file and line for a vertex out of range.
std::vector<bool> read_vertex_mask(const std::filesystem::path& file, int vertex_count);

// Per landmark pair: the distance from the mesh's landmark vertex to the scan's point after the rigid (or,
// with_scale, similarity) Procrustes fit of the mesh's landmark vertices onto the scan's points (the scan's
// units; any frame).
Eigen::VectorXd landmark_errors(const Vertices& mesh, const LandmarkPairs& pairs, bool with_scale = false);

}  // namespace ledvae
