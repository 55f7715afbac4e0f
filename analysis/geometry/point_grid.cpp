#include "analysis/geometry/point_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "analysis/core/errors.h"

namespace ledvae {

namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();
// A surface sampled by n points crosses about G^2 of G^3 buckets: G ~ sqrt(n / 3) puts a few points in each
// crossed bucket, so a point's nearest neighbour is mostly among the 27 buckets around its own; where the
// cloud is sparse (the back of a FLAME head) the search goes on outwards.
constexpr double kPointsPerBucketArea = 3;  // measured on FLAME clouds of 2,048 points: 3 beats 1 and 12
constexpr long long kMaximumCells = 1LL << 22;

int clamp_cell(float v, float origin, float cell, int dim) {
  const float t = std::floor((v - origin) / cell);
  if (!(t >= 0)) return 0;  // also NaN
  return t >= static_cast<float>(dim - 1) ? dim - 1 : static_cast<int>(t);
}

void bounds_of(const Vertices& cloud, float lo[3], float hi[3]) {
  for (int a = 0; a < 3; ++a) {
    lo[a] = static_cast<float>(cloud.col(a).minCoeff());
    hi[a] = static_cast<float>(cloud.col(a).maxCoeff());
  }
}

}  // namespace

bool GridFrame::operator==(const GridFrame& o) const {
  return origin[0] == o.origin[0] && origin[1] == o.origin[1] && origin[2] == o.origin[2] && cell == o.cell && dims[0] == o.dims[0] &&
         dims[1] == o.dims[1] && dims[2] == o.dims[2];
}

GridFrame shared_grid_frame(const std::vector<const Vertices*>& clouds) {
  float lo[3] = {kInfinity, kInfinity, kInfinity}, hi[3] = {-kInfinity, -kInfinity, -kInfinity};
  std::vector<float> extents;
  double points = 0;
  for (const Vertices* c : clouds) {
    if (c->rows() == 0) continue;
    float l[3], h[3];
    bounds_of(*c, l, h);
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], l[a]);
      hi[a] = std::max(hi[a], h[a]);
    }
    extents.push_back(std::max({h[0] - l[0], h[1] - l[1], h[2] - l[2]}));
    points += static_cast<double>(c->rows());
  }
  if (extents.empty()) throw UsageError("nearest-neighbour grid of empty point clouds");
  std::nth_element(extents.begin(), extents.begin() + static_cast<long>(extents.size() / 2), extents.end());
  const float extent = extents[extents.size() / 2];
  const double mean_points = points / static_cast<double>(extents.size());
  const int across = std::max(1, static_cast<int>(std::lround(std::sqrt(mean_points / kPointsPerBucketArea))));
  const float whole = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  GridFrame f;
  f.cell = extent > 0 ? extent / static_cast<float>(across) : (whole > 0 ? whole : 1.0f);
  for (;;) {  // clouds far apart would ask for too many buckets: coarser ones then
    long long cells = 1;
    for (int a = 0; a < 3; ++a) {
      f.origin[a] = lo[a];
      f.dims[a] = std::max(1, static_cast<int>(std::ceil((hi[a] - lo[a]) / f.cell)));
      cells *= f.dims[a];
    }
    if (cells <= kMaximumCells) break;
    f.cell *= 2;
  }
  return f;
}

PointGrid::PointGrid(const Vertices& cloud) {
  if (cloud.rows() == 0) throw UsageError("nearest-neighbour grid of an empty point cloud");
  frame_ = shared_grid_frame({&cloud});
  fill(cloud);
}

PointGrid::PointGrid(const Vertices& cloud, const GridFrame& frame) : frame_(frame) {
  if (cloud.rows() == 0) throw UsageError("nearest-neighbour grid of an empty point cloud");
  fill(cloud);
}

void PointGrid::fill(const Vertices& cloud) {
  const Eigen::Index n = cloud.rows();
  const GridFrame& f = frame_;
  const long long cells = static_cast<long long>(f.dims[0]) * f.dims[1] * f.dims[2];
  std::vector<std::uint32_t> bucket(static_cast<std::size_t>(n));
  bucket_start_.assign(static_cast<std::size_t>(cells) + 1, 0);
  for (Eigen::Index i = 0; i < n; ++i) {
    int c[3];
    for (int a = 0; a < 3; ++a) c[a] = clamp_cell(static_cast<float>(cloud(i, a)), f.origin[a], f.cell, f.dims[a]);
    bucket[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>((static_cast<long long>(c[2]) * f.dims[1] + c[1]) * f.dims[0] + c[0]);
    ++bucket_start_[bucket[static_cast<std::size_t>(i)] + 1];
  }
  for (std::size_t b = 0; b < static_cast<std::size_t>(cells); ++b) {
    if (bucket_start_[b + 1] > 0) occupied_.push_back(static_cast<std::uint32_t>(b));
    bucket_start_[b + 1] += bucket_start_[b];
  }
  std::vector<std::uint32_t> next(bucket_start_.begin(), bucket_start_.end() - 1);
  xyz_.resize(static_cast<std::size_t>(n) * 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::size_t at = next[bucket[static_cast<std::size_t>(i)]]++;
    for (int a = 0; a < 3; ++a) xyz_[at * 3 + static_cast<std::size_t>(a)] = static_cast<float>(cloud(i, a));
  }
}

float PointGrid::nearest_squared(float x, float y, float z, float start_bound, bool achieved, int first_shell) const {
  const GridFrame& f = frame_;
  const float q[3] = {x, y, z};
  int c[3];
  for (int a = 0; a < 3; ++a) c[a] = clamp_cell(q[a], f.origin[a], f.cell, f.dims[a]);
  // Bucket boundaries are computed in float: keep a margin so rounding cannot end a search early.
  const float slack = f.cell * 1e-3f;
  float best = start_bound;
  bool found = false;
  auto scan_bucket = [&](int bx, int by, int bz) {
    const std::size_t id = (static_cast<std::size_t>(bz) * static_cast<std::size_t>(f.dims[1]) + static_cast<std::size_t>(by)) *
                               static_cast<std::size_t>(f.dims[0]) + static_cast<std::size_t>(bx);
    const std::uint32_t first = bucket_start_[id], last = bucket_start_[id + 1];
    if (first == last) return;
    float box = 0;  // skip a bucket whose box is already farther than the best point
    const int b[3] = {bx, by, bz};
    for (int a = 0; a < 3; ++a) {
      const float low = f.origin[a] + static_cast<float>(b[a]) * f.cell - slack, high = low + f.cell + 2 * slack;
      const float d = q[a] < low ? low - q[a] : (q[a] > high ? q[a] - high : 0.0f);
      box += d * d;
    }
    if (box >= best) return;
    for (const float *p = xyz_.data() + 3 * static_cast<std::size_t>(first), *end = xyz_.data() + 3 * static_cast<std::size_t>(last); p != end;
         p += 3) {
      const float dx = x - p[0], dy = y - p[1], dz = z - p[2];
      const float d = dx * dx + dy * dy + dz * dz;
      if (d < best) {
        best = d;
        found = true;
      }
    }
  };
  const int max_shell = std::max({f.dims[0], f.dims[1], f.dims[2]});
  for (int r = 0; r <= max_shell; ++r) {
    if (r < first_shell) continue;  // the caller has scanned these shells (sum_nearest_squared's block)
    // The buckets at Chebyshev distance exactly r from c, clipped to the grid.
    const int z0 = std::max(c[2] - r, 0), z1 = std::min(c[2] + r, f.dims[2] - 1);
    const int y0 = std::max(c[1] - r, 0), y1 = std::min(c[1] + r, f.dims[1] - 1);
    const int x0 = std::max(c[0] - r, 0), x1 = std::min(c[0] + r, f.dims[0] - 1);
    for (int bz = z0; bz <= z1; ++bz)
      for (int by = y0; by <= y1; ++by) {
        if (std::abs(bz - c[2]) == r || std::abs(by - c[1]) == r) {
          for (int bx = x0; bx <= x1; ++bx) scan_bucket(bx, by, bz);
        } else {
          if (c[0] - r >= 0) scan_bucket(c[0] - r, by, bz);
          if (r > 0 && c[0] + r < f.dims[0]) scan_bucket(c[0] + r, by, bz);
        }
      }
    // Every bucket not yet visited lies beyond one face of the box of shells 0..r.
    float beyond = kInfinity;
    for (int a = 0; a < 3; ++a) {
      if (c[a] + r + 1 < f.dims[a]) beyond = std::min(beyond, std::max(0.0f, f.origin[a] + static_cast<float>(c[a] + r + 1) * f.cell - q[a]));
      if (c[a] - r - 1 >= 0) beyond = std::min(beyond, std::max(0.0f, q[a] - (f.origin[a] + static_cast<float>(c[a] - r) * f.cell)));
    }
    if (beyond == kInfinity) break;
    beyond = std::max(0.0f, beyond - slack);
    if (beyond * beyond >= best) break;
  }
  // A start bound below the true distance finds nothing: search again without it.
  if (!found && !achieved && start_bound < kInfinity) return nearest_squared(x, y, z, kInfinity, false, first_shell);
  return best;
}

double PointGrid::sum_nearest_squared(const PointGrid& other) const {
  double sum = 0;
  if (!(frame_ == other.frame_)) {
    for (std::size_t i = 0; i < size(); ++i) sum += other.nearest_squared(xyz_[3 * i], xyz_[3 * i + 1], xyz_[3 * i + 2]);
    return sum;
  }
  const GridFrame& f = frame_;
  const float slack = f.cell * 1e-3f;
  const float* theirs = other.xyz_.data();
  for (const std::uint32_t id : occupied_) {
    const int cx = static_cast<int>(id % static_cast<std::uint32_t>(f.dims[0]));
    const int cy = static_cast<int>((id / static_cast<std::uint32_t>(f.dims[0])) % static_cast<std::uint32_t>(f.dims[1]));
    const int cz = static_cast<int>(id / static_cast<std::uint32_t>(f.dims[0] * f.dims[1]));
    const int c[3] = {cx, cy, cz};
    // The other cloud's points in the 3 x 3 x 3 block around this bucket: 9 runs along x, contiguous.
    std::uint32_t run_first[9], run_last[9];
    int runs = 0;
    const int x0 = std::max(cx - 1, 0), x1 = std::min(cx + 1, f.dims[0] - 1);
    for (int bz = std::max(cz - 1, 0); bz <= std::min(cz + 1, f.dims[2] - 1); ++bz)
      for (int by = std::max(cy - 1, 0); by <= std::min(cy + 1, f.dims[1] - 1); ++by) {
        const std::size_t row = (static_cast<std::size_t>(bz) * static_cast<std::size_t>(f.dims[1]) + static_cast<std::size_t>(by)) *
                                static_cast<std::size_t>(f.dims[0]);
        const std::uint32_t first = other.bucket_start_[row + static_cast<std::size_t>(x0)], last = other.bucket_start_[row + static_cast<std::size_t>(x1) + 1];
        if (first < last) {
          run_first[runs] = first;
          run_last[runs] = last;
          ++runs;
        }
      }
    // Beyond the block's faces (where the grid goes on) every point is at least this far away.
    float low[3], high[3];
    for (int a = 0; a < 3; ++a) {
      low[a] = c[a] - 1 > 0 ? f.origin[a] + static_cast<float>(c[a] - 1) * f.cell + slack : -kInfinity;
      high[a] = c[a] + 2 < f.dims[a] ? f.origin[a] + static_cast<float>(c[a] + 2) * f.cell - slack : kInfinity;
    }
    for (std::uint32_t i = bucket_start_[id]; i < bucket_start_[id + 1]; ++i) {
      const float x = xyz_[3 * i], y = xyz_[3 * i + 1], z = xyz_[3 * i + 2];
      float best = kInfinity;
      for (int r = 0; r < runs; ++r)
        for (const float *p = theirs + 3 * static_cast<std::size_t>(run_first[r]), *end = theirs + 3 * static_cast<std::size_t>(run_last[r]);
             p != end; p += 3) {
          const float dx = x - p[0], dy = y - p[1], dz = z - p[2];
          const float d = dx * dx + dy * dy + dz * dz;
          best = d < best ? d : best;
        }
      const float inside = std::min({x - low[0], high[0] - x, y - low[1], high[1] - y, z - low[2], high[2] - z});
      if (!(inside > 0 && best <= inside * inside)) best = other.nearest_squared(x, y, z, best, best < kInfinity, 2);
      sum += best;
    }
  }
  return sum;
}

}  // namespace ledvae
