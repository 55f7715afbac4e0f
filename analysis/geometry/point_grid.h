// Exact nearest-neighbour squared distances to a point cloud (P x 3, rows are points) through a
// uniform grid of buckets over its bounding box; single precision, as the Chamfer kernels use.
#pragma once
#include <cstdint>
#include <vector>

#include "analysis/geometry/mesh.h"

namespace ledvae {

class PointGrid {
 public:
  // Buckets sized for a few points each on a surface-like cloud; UsageError for an empty cloud.
  explicit PointGrid(const Vertices& cloud);

  // min_b |q - b|^2 over the cloud's points, exactly (the search stops only when no unvisited bucket
  // can hold a closer point). `start_bound` (>= the answer, e.g. from a neighbouring query) may prune.
  float nearest_squared(float x, float y, float z, float start_bound) const;
  float nearest_squared(float x, float y, float z) const;

  // The cloud's points in bucket order (x, y, z interleaved): queries taken in this order are spatially
  // coherent, which keeps the searches short and in cache.
  const std::vector<float>& points_in_bucket_order() const { return xyz_; }
  std::size_t size() const { return xyz_.size() / 3; }

 private:
  float origin_[3] = {0, 0, 0};
  float cell_ = 1;
  int dims_[3] = {1, 1, 1};
  std::vector<std::uint32_t> bucket_start_;  // dims product + 1 offsets into the points
  std::vector<float> xyz_;
};

}  // namespace ledvae
