// Exact nearest-neighbour squared distances to a point cloud (P x 3, rows are points) through a
// uniform grid of buckets; single precision, as the Chamfer kernels use. Clouds bucketed in one shared
// GridFrame can be matched bucket against bucket (sum_nearest_squared), which is what makes the Chamfer
// matrices of hundreds of clouds fast.
#pragma once
#include <cstdint>
#include <vector>

#include "analysis/geometry/mesh.h"

namespace ledvae {

// Where the buckets are: origin, cube size, and the counts along x, y and z (x varies fastest).
struct GridFrame {
  float origin[3] = {0, 0, 0};
  float cell = 1;
  int dims[3] = {1, 1, 1};
  bool operator==(const GridFrame& o) const;
};

// One frame over the bounding box of all `clouds`, its buckets sized for one cloud of their median
// extent and mean size (a few points per bucket the surface crosses). UsageError for no points.
GridFrame shared_grid_frame(const std::vector<const Vertices*>& clouds);

class PointGrid {
 public:
  explicit PointGrid(const Vertices& cloud);                     // in a frame of its own
  PointGrid(const Vertices& cloud, const GridFrame& frame);       // UsageError for an empty cloud

  // min_b |q - b|^2 over the cloud's points, exactly (the search stops only when no unvisited bucket
  // can hold a closer point). `start_bound` (>= the answer) may prune; `achieved`: some point is at
  // exactly that distance, so it is the answer when nothing closer is found. `first_shell`: the shells of
  // buckets around the point's own (Chebyshev distance) below it were already scanned by the caller.
  float nearest_squared(float x, float y, float z, float start_bound = 3.4e38f, bool achieved = false, int first_shell = 0) const;

  // Sum over this grid's points of the squared distance to the nearest point of `other`. In one shared
  // frame each bucket's points are matched against the 27 buckets around it (exact whenever the best
  // distance is within the block; else a full search); otherwise point by point.
  double sum_nearest_squared(const PointGrid& other) const;

  // The cloud's points in bucket order (x, y, z interleaved).
  const std::vector<float>& points_in_bucket_order() const { return xyz_; }
  std::size_t size() const { return xyz_.size() / 3; }
  const GridFrame& frame() const { return frame_; }

 private:
  void fill(const Vertices& cloud);
  GridFrame frame_;
  std::vector<std::uint32_t> bucket_start_;  // cells + 1 offsets into the points
  std::vector<std::uint32_t> occupied_;      // ids of the non-empty buckets, ascending
  std::vector<float> xyz_;
};

}  // namespace ledvae
