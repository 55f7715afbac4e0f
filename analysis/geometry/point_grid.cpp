#include "analysis/geometry/point_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "analysis/core/errors.h"

namespace ledvae {

namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();

int clamp_cell(float v, float origin, float cell, int dim) {
  const float t = std::floor((v - origin) / cell);
  if (!(t >= 0)) return 0;  // also NaN
  return t >= static_cast<float>(dim - 1) ? dim - 1 : static_cast<int>(t);
}

}  // namespace

PointGrid::PointGrid(const Vertices& cloud) {
  const Eigen::Index n = cloud.rows();
  if (n == 0) throw UsageError("nearest-neighbour grid of an empty point cloud");
  float lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = static_cast<float>(cloud.col(a).minCoeff());
    hi[a] = static_cast<float>(cloud.col(a).maxCoeff());
  }
  const float extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  // A surface sampled by n points crosses about G^2 of G^3 buckets: G ~ sqrt(n / 3) puts a few points in
  // each crossed bucket, so a search mostly ends after the first shell of neighbours.
  const int across = std::max(1, static_cast<int>(std::lround(std::sqrt(static_cast<double>(n) / 3.0))));
  cell_ = extent > 0 ? extent / static_cast<float>(across) : 1.0f;
  long long cells = 1;
  for (int a = 0; a < 3; ++a) {
    origin_[a] = lo[a];
    dims_[a] = std::clamp(static_cast<int>(std::ceil((hi[a] - lo[a]) / cell_)), 1, across);
    cells *= dims_[a];
  }
  auto bucket_of = [&](Eigen::Index i) {
    int c[3];
    for (int a = 0; a < 3; ++a) c[a] = clamp_cell(static_cast<float>(cloud(i, a)), origin_[a], cell_, dims_[a]);
    return (static_cast<long long>(c[2]) * dims_[1] + c[1]) * dims_[0] + c[0];
  };
  bucket_start_.assign(static_cast<std::size_t>(cells) + 1, 0);
  std::vector<long long> bucket(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    bucket[static_cast<std::size_t>(i)] = bucket_of(i);
    ++bucket_start_[static_cast<std::size_t>(bucket[static_cast<std::size_t>(i)]) + 1];
  }
  for (std::size_t b = 0; b < static_cast<std::size_t>(cells); ++b) bucket_start_[b + 1] += bucket_start_[b];
  std::vector<std::uint32_t> fill(bucket_start_.begin(), bucket_start_.end() - 1);
  xyz_.resize(static_cast<std::size_t>(n) * 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::size_t at = fill[static_cast<std::size_t>(bucket[static_cast<std::size_t>(i)])]++;
    for (int a = 0; a < 3; ++a) xyz_[at * 3 + static_cast<std::size_t>(a)] = static_cast<float>(cloud(i, a));
  }
}

float PointGrid::nearest_squared(float x, float y, float z) const { return nearest_squared(x, y, z, kInfinity); }

float PointGrid::nearest_squared(float x, float y, float z, float start_bound) const {
  const float q[3] = {x, y, z};
  int c[3];
  for (int a = 0; a < 3; ++a) c[a] = clamp_cell(q[a], origin_[a], cell_, dims_[a]);
  // Bucket boundaries are computed in float: keep a margin so rounding cannot end a search early.
  const float slack = cell_ * 1e-3f;
  float best = start_bound;
  bool found = false;
  auto scan_bucket = [&](int bx, int by, int bz) {
    // Skip a bucket whose box is already farther than the best point.
    float box = 0;
    const int b[3] = {bx, by, bz};
    for (int a = 0; a < 3; ++a) {
      const float low = origin_[a] + static_cast<float>(b[a]) * cell_ - slack, high = low + cell_ + 2 * slack;
      const float d = q[a] < low ? low - q[a] : (q[a] > high ? q[a] - high : 0.0f);
      box += d * d;
    }
    if (box >= best) return;
    const std::size_t id = (static_cast<std::size_t>(bz) * static_cast<std::size_t>(dims_[1]) + static_cast<std::size_t>(by)) *
                               static_cast<std::size_t>(dims_[0]) + static_cast<std::size_t>(bx);
    const float* p = xyz_.data() + 3 * static_cast<std::size_t>(bucket_start_[id]);
    const float* end = xyz_.data() + 3 * static_cast<std::size_t>(bucket_start_[id + 1]);
    for (; p != end; p += 3) {
      const float dx = x - p[0], dy = y - p[1], dz = z - p[2];
      const float d = dx * dx + dy * dy + dz * dz;
      if (d < best) {
        best = d;
        found = true;
      }
    }
  };
  const int max_shell = std::max({dims_[0], dims_[1], dims_[2]});
  for (int r = 0; r <= max_shell; ++r) {
    // The buckets at Chebyshev distance exactly r from c, clipped to the grid.
    const int z0 = std::max(c[2] - r, 0), z1 = std::min(c[2] + r, dims_[2] - 1);
    const int y0 = std::max(c[1] - r, 0), y1 = std::min(c[1] + r, dims_[1] - 1);
    const int x0 = std::max(c[0] - r, 0), x1 = std::min(c[0] + r, dims_[0] - 1);
    for (int bz = z0; bz <= z1; ++bz)
      for (int by = y0; by <= y1; ++by) {
        if (std::abs(bz - c[2]) == r || std::abs(by - c[1]) == r) {
          for (int bx = x0; bx <= x1; ++bx) scan_bucket(bx, by, bz);
        } else {
          if (c[0] - r >= 0) scan_bucket(c[0] - r, by, bz);
          if (r > 0 && c[0] + r < dims_[0]) scan_bucket(c[0] + r, by, bz);
        }
      }
    // Every bucket not yet visited lies beyond one face of the box of shells 0..r.
    float beyond = kInfinity;
    for (int a = 0; a < 3; ++a) {
      if (c[a] + r + 1 < dims_[a]) beyond = std::min(beyond, std::max(0.0f, origin_[a] + static_cast<float>(c[a] + r + 1) * cell_ - q[a]));
      if (c[a] - r - 1 >= 0) beyond = std::min(beyond, std::max(0.0f, q[a] - (origin_[a] + static_cast<float>(c[a] - r) * cell_)));
    }
    if (beyond == kInfinity) break;
    beyond = std::max(0.0f, beyond - slack);
    if (beyond * beyond >= best) break;
  }
  // A start bound below the true distance finds nothing: search again without it.
  if (!found && start_bound != kInfinity) return nearest_squared(x, y, z, kInfinity);
  return best;
}

}  // namespace ledvae
