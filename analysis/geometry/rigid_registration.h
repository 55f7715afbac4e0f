// Rigid or similarity point-to-plane ICP of a point set (a scan's vertices, any order) onto a surface (the model's
// mean shape): the Alignment x' = s R x + t that brings the points onto the surface, and a multi-start
// search for scans in an arbitrary pose. Matches that land on the surface's boundary (the scan covers
// what the template does not), that are farther than a robust cut-off, or whose normals disagree are
// not used, so holes, crops and extra anatomy do not pull the pose.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "analysis/geometry/alignment.h"
#include "analysis/geometry/surface_index.h"

namespace ledvae {

struct IcpOptions {
  bool with_scale = true;
  int iterations = 60;
  double tolerance = 1e-3;      // stop when a step moves the points by less than this fraction of the inlier RMS
  double reject_factor = 2.5;   // matches beyond reject_factor x the median distance (or min_cutoff) are unused
  double min_cutoff = 0;        // a floor for the cut-off, in surface units (the scan's noise)
  double max_normal_angle_degrees = 75;  // with normals given
  int threads = 1;
  std::vector<bool> used_faces;  // the surface's faces whose matches are used (empty: all)
};

struct IcpResult {
  Alignment transform;          // points -> the surface's frame
  double median_distance = 0;   // of all points after the fit, surface units
  double inlier_rms = 0;        // of the used matches
  double inlier_share = 0;      // share of points used in the last iteration
  int iterations = 0;
};

// ICP from `start`. `normals` (rows as points, unit, in the points' frame) may be empty.
IcpResult icp(const Vertices& points, const Vertices& normals, const SurfaceIndex& surface, const Alignment& start,
              const IcpOptions& options);

struct PoseSearchOptions {
  IcpOptions icp;
  int coarse_points = 1500;     // points used to rank the starts
  int coarse_iterations = 20;
};

// Tries the principal-axes alignments of the points onto the surface's vertices (four proper sign
// choices) and rotations of 0 and +-45 degrees about each axis of the identity, centroids matched,
// each refined by a coarse ICP; the best by inlier share and median distance is refined with every
// point. Deterministic: the starts and the subsample are fixed.
IcpResult search_pose(const Vertices& points, const Vertices& normals, const SurfaceIndex& surface,
                      const PoseSearchOptions& options);

// The given rows of m, in order (m itself when it has no rows: absent normals stay absent).
Vertices select_rows(const Vertices& m, const Eigen::VectorXi& rows);
// Every k-th row so that at most `count` remain (all when count <= 0 or fewer rows).
Eigen::VectorXi even_subsample(Eigen::Index rows, int count);

}  // namespace ledvae
