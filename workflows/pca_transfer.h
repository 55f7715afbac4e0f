// A PCA shape model of another topology (a public morphable model, e.g. the ICT Face Model) carried
// into a template's topology: the source mean is registered like a raw scan (pose, then non-rigid ICP
// of the template onto it), and every component is read off the posed source at the closest surface
// point of each registered template vertex (barycentric interpolation of the component's vertex
// displacements, rotated and scaled by the pose). Output: mean.ply (template faces), components.npy
// (C x 3N, template order, interleaved xyz), variances.npy (the source's) — what `ledvae sample` reads —
// and support.csv.
#pragma once
#include <filesystem>
#include <optional>

#include "analysis/shape/pca_model.h"
#include "analysis/geometry/registration.h"
#include "analysis/io/landmarks.h"

namespace ledvae {

struct PcaTransferOptions {
  double source_scale = 1;      // template units per source unit, applied before the registration
  RegistrationOptions registration;  // stages NicpOnly; lengths in template units
  // Landmarks named on both meshes (scan_points: the source mean's, in source units): the pose starts from
  // their Procrustes fit and non-rigid ICP pulls the template's landmark vertices onto the source's, so the
  // carried model corresponds anatomically there instead of wherever closest points slide to.
  std::optional<LandmarkPairs> landmarks;
};

struct PcaTransfer {
  PcaModel model;               // template topology and frame
  Registration registration;    // of the (scaled) source mean onto the template
  double source_spread_ratio = 0;  // RMS spread of the scaled source mean / the template's
};

// InputError when the scaled source is more than 4 times larger or smaller than the template (wrong
// units: give source_scale).
PcaTransfer transfer_pca_model(const PcaModel& source, const Mesh& template_mesh, const PcaTransferOptions& options);

// Landmarks named in both files (CSV name,vertex): the source mean's vertices as the scan side of the
// pairs. InputError naming the file for a bad row, or when fewer than three names are shared.
LandmarkPairs pair_model_landmarks(const Mesh& source_mean, const TemplateLandmarks& on_source, const TemplateLandmarks& on_template);

// The vertex displacements of `components` (C x 3N_source) of a mesh whose vertices move by `pose`,
// interpolated at surface points (one per target vertex): C x 3 N_target.
Eigen::MatrixXd interpolate_components(const Eigen::MatrixXd& components, const Faces& source_faces,
                                       const Alignment& pose, const std::vector<SurfacePoint>& at);

void write_pca_model(const std::filesystem::path& out, const PcaModel& model, bool force);
// The model and support.csv: per template vertex, its distance to the source mean's surface (mm) and
// whether the source supports it (a vertex it does not cover takes the displacements of the nearest
// source point: extrapolated).
void write_pca_transfer(const std::filesystem::path& out, const PcaTransfer& transfer, double mm_per_unit, bool force);

}  // namespace ledvae
