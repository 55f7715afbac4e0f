#include "workflows/pca_transfer.h"

#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/io/mesh_io.h"
#include "analysis/io/npy.h"
#include "workflows/scan_screening.h"

namespace ledvae {

Eigen::MatrixXd interpolate_components(const Eigen::MatrixXd& components, const Faces& source_faces,
                                       const Alignment& pose, const std::vector<SurfacePoint>& at) {
  // A displacement d moves with the pose's linear part only: s R d (the translation cancels).
  const Eigen::Matrix3d linear = pose.scale * pose.rotation;
  Eigen::MatrixXd out(components.rows(), 3 * static_cast<Eigen::Index>(at.size()));
  for (Eigen::Index c = 0; c < components.rows(); ++c) {
    for (size_t i = 0; i < at.size(); ++i) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      for (int k = 0; k < 3; ++k) {
        const Eigen::Index v = source_faces(at[i].face, k);
        d += at[i].barycentric[k] * components.row(c).segment<3>(3 * v).transpose();
      }
      out.row(c).segment<3>(3 * static_cast<Eigen::Index>(i)) = (linear * d).transpose();
    }
  }
  return out;
}

PcaTransfer transfer_pca_model(const PcaModel& source, const Mesh& template_mesh, const PcaTransferOptions& o) {
  if (!(o.source_scale > 0 && std::isfinite(o.source_scale))) throw UsageError("the source scale must be positive");
  if (o.registration.nicp.stiffness.empty()) throw UsageError("--stiffness needs at least one value");
  if (!(o.registration.noise > 0) || !(o.registration.max_distance > 0)) throw UsageError("--noise-mm and --max-distance-mm must be positive");
  if (source.mean.F.rows() == 0) throw InputError("the PCA model's mean.ply has no faces");
  Mesh scaled = source.mean;
  scaled.V *= o.source_scale;
  PcaTransfer t;
  t.source_spread_ratio = vertex_spread(scaled.V) / vertex_spread(template_mesh.V);
  if (t.source_spread_ratio > 4 || t.source_spread_ratio < 0.25)
    throw InputError("the PCA model's mean is " + std::to_string(t.source_spread_ratio) +
                     " times the size of the template; wrong units? (give the millimetres per unit of both)");
  RegistrationModel target;
  target.template_mesh = Mesh{template_mesh.V, template_mesh.F, {}};
  RegistrationOptions registration = o.registration;
  registration.stages = FitStages::NicpOnly;
  if (o.landmarks) {
    LandmarkPairs pairs = *o.landmarks;
    pairs.scan_points *= o.source_scale;
    registration.nicp_follows_landmarks = true;
    t.registration = register_scan(scaled, target, registration, &pairs);
  } else {
    t.registration = register_scan(scaled, target, registration);
  }

  const Vertices posed = apply_alignment(t.registration.pose, scaled.V);
  const SurfaceIndex surface(posed, scaled.F);
  const std::vector<SurfacePoint> at = surface.closest_all(t.registration.registered.V, registration.threads);
  Alignment pose = t.registration.pose;
  pose.scale *= o.source_scale;  // the components are in source units
  t.model.components = interpolate_components(source.components, scaled.F, pose, at);
  t.model.variances = source.variances;
  t.model.mean = Mesh{t.registration.registered.V, template_mesh.F, {}};
  return t;
}

LandmarkPairs pair_model_landmarks(const Mesh& source_mean, const TemplateLandmarks& on_source, const TemplateLandmarks& on_template) {
  ScanLandmarks points;
  points.names = on_source.names;
  points.points.resize(static_cast<Eigen::Index>(on_source.vertices.size()), 3);
  for (size_t k = 0; k < on_source.vertices.size(); ++k) points.points.row(static_cast<Eigen::Index>(k)) = source_mean.V.row(on_source.vertices[k]);
  LandmarkPairs pairs = pair_landmarks(on_template, points);
  check_landmark_pairs(pairs);
  return pairs;
}

namespace {
void write_model_files(const std::filesystem::path& folder, const PcaModel& model) {
  PlyWriteOptions mesh_options;
  mesh_options.colours = false;
  mesh_options.double_precision = true;
  write_ply(folder / "mean.ply", model.mean, mesh_options);
  write_npy_matrix<double>(folder / "components.npy", model.components);
  write_npy_matrix<double>(folder / "variances.npy", model.variances, true);
}
}  // namespace

void write_pca_model(const std::filesystem::path& out, const PcaModel& model, bool force) {
  StagedDirectory staged(out, force);
  write_model_files(staged.path(), model);
  staged.commit();
}

void write_pca_transfer(const std::filesystem::path& out, const PcaTransfer& transfer, double mm_per_unit, bool force) {
  StagedDirectory staged(out, force);
  write_model_files(staged.path(), transfer.model);
  write_file_atomically(staged.path() / "support.csv", [&](std::ostream& f) {
    f << "vertex,distance_mm,supported\n";
    const Registration& r = transfer.registration;
    for (Eigen::Index v = 0; v < r.distance.size(); ++v)
      f << v << ',' << r.distance[v] * mm_per_unit << ',' << (r.supported[static_cast<size_t>(v)] ? 1 : 0) << '\n';
  });
  staged.commit();
}

}  // namespace ledvae
