#include "analysis/geometry/point_grid.h"

#include <gtest/gtest.h>

#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"

namespace ledvae {
namespace {

float brute_nearest(const Vertices& cloud, const Eigen::RowVector3d& q) {
  float best = std::numeric_limits<float>::infinity();
  for (Eigen::Index i = 0; i < cloud.rows(); ++i) {
    float d = 0;
    for (int a = 0; a < 3; ++a) {
      const float t = static_cast<float>(q[a]) - static_cast<float>(cloud(i, a));
      d += t * t;
    }
    best = std::min(best, d);
  }
  return best;
}

// Points on a unit sphere's cap (a surface, as the meshes' samples are), some queries far outside it.
Vertices cap(Rng& rng, int n) {
  Vertices v(n, 3);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d p(rng.normal(), rng.normal(), std::abs(rng.normal()));
    v.row(i) = p.normalized().transpose();
  }
  return v;
}

void expect_exact(const Vertices& cloud, Rng& rng, double spread) {
  const PointGrid grid(cloud);
  ASSERT_EQ(grid.size(), static_cast<std::size_t>(cloud.rows()));
  for (int t = 0; t < 300; ++t) {
    const Eigen::RowVector3d q(spread * rng.normal(), spread * rng.normal(), spread * rng.normal());
    const float exact = brute_nearest(cloud, q);
    const float x = static_cast<float>(q[0]), y = static_cast<float>(q[1]), z = static_cast<float>(q[2]);
    EXPECT_FLOAT_EQ(grid.nearest_squared(x, y, z), exact);
    // A valid start bound changes nothing; one below the answer is recovered from.
    EXPECT_FLOAT_EQ(grid.nearest_squared(x, y, z, exact * 1.5f + 1e-6f), exact);
    EXPECT_FLOAT_EQ(grid.nearest_squared(x, y, z, exact * 0.5f), exact);
  }
}

TEST(PointGrid, NearestEqualsBruteForceOnSurfacesAndFarOutside) {
  Rng rng(11);
  expect_exact(cap(rng, 2048), rng, 0.6);  // queries inside the box
  expect_exact(cap(rng, 500), rng, 5.0);   // mostly far outside it
}

TEST(PointGrid, NearestEqualsBruteForceOnDegenerateClouds) {
  Rng rng(12);
  Vertices same = Vertices::Constant(40, 3, 0.25);
  expect_exact(same, rng, 1.0);
  Vertices line = Vertices::Zero(60, 3);
  for (int i = 0; i < 60; ++i) line(i, 0) = 0.1 * i;
  expect_exact(line, rng, 2.0);
  Vertices plane = Vertices::Zero(400, 3);
  for (int i = 0; i < 400; ++i) plane.row(i) << rng.uniform(), rng.uniform(), 0;
  expect_exact(plane, rng, 1.0);
  Vertices one = Vertices::Zero(1, 3);
  expect_exact(one, rng, 1.0);
}

TEST(PointGrid, AnEmptyCloudIsRefused) { EXPECT_THROW(PointGrid(Vertices(0, 3)), UsageError); }

}  // namespace
}  // namespace ledvae
