// Correspondence along the surface from local shape: a fitted mesh (template topology, on or near the
// scan) is moved by a smooth 3D field u (per vertex, mesh units) towards the scan points whose local
// shape matches its own. The shape descriptor of a point p with unit normal n at radius r is
//   h_r(p) = n . (p - c_r(p)) / r,
// c_r(p) the area-weighted mean of the mesh's vertices within r of p: the height of p above the local
// surface (positive on a ridge or tip, negative in a crease; about r H / 2 for mean curvature H).
// Each trusted vertex i (off the scan's boundary, within the cut-off, normals agreeing) compares its
// descriptors, computed once on the start mesh, with those of the scan's vertices within the search
// radius of its closest point c_i, and takes the soft match
//   t_i = sum_j w_j p_j / sum_j w_j,   w_j = exp(-D_ij / temperature - |p_j - c_i|^2 / R^2),
// D_ij the mean squared descriptor difference (per radius, in units of the scan's robust spread). Where
// the scan is featureless the soft match is c_i itself; the weight of vertex i in the field is the
// descriptor contrast among its candidates, so features steer and flat regions follow through
//   min_u  sum_i g_i |x_i + u_i - t_i|^2 + alpha sum_edges |u_i - u_j|^2,
// g_i = contrast_i / (1 + contrast_i) + floor_weight (unsupported vertices: floor_weight towards u = 0).
#pragma once
#include <vector>

#include "analysis/geometry/mesh.h"
#include "analysis/geometry/nicp.h"
#include "analysis/geometry/surface_index.h"

namespace ledvae {

struct FeatureRefinementOptions {
  std::vector<double> radii;                  // descriptor radii, mesh units (register: 4, 8 and 16 mm)
  std::vector<double> search_radii;           // R per pass, decreasing, mesh units (register: 8, 5, 3 mm)
  std::vector<double> smoothness = {100, 50, 25};  // alpha per pass (data weight at most 1 per vertex)
  double temperature = 0.5;                   // of the descriptor term in the soft match
  double floor_weight = 0.02;                 // weight of a featureless vertex's match (and of u = 0 where unsupported)
  double reject_factor = 3.0;                 // matches beyond reject_factor x the median distance are unused
  double min_cutoff = 0;                      // a floor for that cut-off, mesh units
  double max_normal_angle_degrees = 60;
  int threads = 1;
};

// Per vertex of `mesh` (its faces, vertex normals oriented by its winding): h_r at each radius, one column
// per radius.
Eigen::MatrixXd shape_descriptors(const Mesh& mesh, const std::vector<double>& radii, int threads = 1);

// `start` (template faces, positions near the scan) moved along the scan by the field u; the result's
// distance and supported are as nicp()'s. `scan_mesh` is the scan `scan` indexes (its vertices are the
// candidates). InputError for empty meshes or options whose lists differ in length.
NicpResult refine_by_features(const Mesh& start, const Mesh& scan_mesh, const SurfaceIndex& scan, const FeatureRefinementOptions& options);

}  // namespace ledvae
