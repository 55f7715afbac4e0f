// Optimal-step non-rigid ICP (Amberg, Romdhani and Vetter, CVPR 2007): every template vertex i gets
// an affine map X_i (4 x 3) minimising  alpha^2 ||(M (x) G) X||^2 + ||W (D X - U)||^2  for a decreasing
// stiffness alpha, where M is the edge-vertex incidence, G = diag(1, 1, 1, gamma), D holds the start
// positions [v_i 1] and U the closest scan points; with landmarks, also beta^2 ||D_L X - U_L||^2 (the
// paper's landmark term: named template vertices pulled onto given points). The template's topology is kept. Vertices without a
// trustworthy match (on the scan's boundary, beyond the robust cut-off, normals disagreeing) are held
// to their start position with a weak weight, so where the scan has a hole the start (the prior) stays.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "analysis/geometry/mesh.h"
#include "analysis/geometry/surface_index.h"

namespace ledvae {

struct NicpOptions {
  // In the start mesh's normalised frame (centred, unit RMS spread), so they do not depend on units.
  std::vector<double> stiffness = {50, 20, 10, 5, 2};
  int iterations_per_stiffness = 4;
  double convergence = 1e-5;        // stop a stiffness when the mean |X change| falls below this
  double gamma = 1.0;               // weight of the translation column against the linear part
  double unsupported_weight = 0.1;  // pull of a vertex without a match towards its start position
  double reject_factor = 3.0;       // matches beyond reject_factor x the median distance are unused
  double min_cutoff = 0;            // a floor for that cut-off, in mesh units
  double max_normal_angle_degrees = 60;
  // Landmarks: template vertices (rows of the start mesh) and the points they must reach (the scan's
  // frame). Each adds beta^2 ||[v_i 1] X_i - u||^2, beta = landmark_weight times a trusted match's weight.
  std::vector<int> landmark_vertices;
  Vertices landmark_targets;
  double landmark_weight = 10;
  int threads = 1;
};

struct NicpResult {
  Vertices V;                       // the fitted template vertices, template order
  Eigen::VectorXd distance;         // per vertex: distance to the scan surface after the fit
  std::vector<bool> supported;      // per vertex: whether a scan point supported it in the last step
  int iterations = 0;
};

// Points `start` (the template's faces, start positions) onto `scan`, both in the same frame.
NicpResult nicp(const Mesh& start, const SurfaceIndex& scan, const NicpOptions& options);

// A template vertex's match on the scan is used when it is off the scan's boundary, within the
// cut-off and (normals given) with normals within the angle: facing the same way when the two surfaces
// are oriented alike (register orients the scan first), so that the front of an ear or a lip never
// matches the back of one; either way when `oriented` is false.
bool match_is_trusted(const SurfacePoint& hit, const Eigen::RowVector3d& vertex_normal, double cutoff, double cos_limit,
                      bool oriented = true);

}  // namespace ledvae
