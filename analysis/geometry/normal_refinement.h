// Free-form refinement of a fitted mesh along its own normals: vertex i moves to x_i + d_i n_i, the
// scalar field d (per vertex, mesh units, + along the start's normals) minimising
//   sum_i w_i (d_i - s_i)^2 + alpha sum_edges (d_i - d_j)^2
// with s_i the signed distance to the scan along n_i (point-to-plane at the closest trusted point),
// w_i = 1 where trusted and unsupported_weight^2 (towards 0, the start) elsewhere, so that over a hole
// the field carries the rim's offsets in, weakly pulled to the start; alpha follows a decreasing
// schedule, a few closest-point passes each. A surface fixes only where the surface is, not
// which point of it a vertex is: the tangential part of the correspondence is left to the start.
#pragma once
#include <vector>

#include "analysis/geometry/mesh.h"
#include "analysis/geometry/nicp.h"
#include "analysis/geometry/surface_index.h"

namespace ledvae {

struct NormalRefinementOptions {
  std::vector<double> smoothness = {30, 10, 3, 1};  // alpha per stage (data weight 1 per vertex)
  int iterations_per_stage = 2;
  double unsupported_weight = 0.1;
  double reject_factor = 3.0;       // matches beyond reject_factor x the median distance are unused
  double min_cutoff = 0;            // a floor for that cut-off, mesh units
  double max_normal_angle_degrees = 60;
  int threads = 1;
};

// `start` (template faces, start positions) refined onto `scan`, both in the same frame; the result's
// distance and supported are as nicp()'s.
NicpResult refine_along_normals(const Mesh& start, const SurfaceIndex& scan, const NormalRefinementOptions& options);

}  // namespace ledvae
