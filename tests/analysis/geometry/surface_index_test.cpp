#include "analysis/geometry/surface_index.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "analysis/core/errors.h"

namespace ledvae {
namespace {

// Two triangles forming the unit square in z = 0, split along the diagonal 0-2; every edge but the
// diagonal is a boundary edge.
struct Square {
  Vertices V;
  Faces F;
  Square() : V(4, 3), F(2, 3) {
    V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
    F << 0, 1, 2, 0, 2, 3;
  }
};

TEST(SurfaceIndex, ClosestPointsBarycentricWeightsAndNormalsAreExact) {
  const Square s;
  const SurfaceIndex index(s.V, s.F);
  const SurfacePoint above = index.closest(Eigen::RowVector3d(0.75, 0.25, 2.0));
  EXPECT_EQ(above.face, 0);
  EXPECT_NEAR((above.point - Eigen::RowVector3d(0.75, 0.25, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR(above.distance, 2.0, 1e-12);
  // (0.75, 0.25) = 0.25 v0 + 0.5 v1 + 0.25 v2.
  EXPECT_NEAR((above.barycentric - Eigen::RowVector3d(0.25, 0.5, 0.25)).norm(), 0, 1e-12);
  EXPECT_NEAR((above.normal - Eigen::RowVector3d(0, 0, 1)).norm(), 0, 1e-12);
  EXPECT_FALSE(above.on_boundary);
}

TEST(SurfaceIndex, ASegmentThroughTheSurfaceIsBlockedAndOneBesideOrShortOfItIsNot) {
  const Square s;
  const SurfaceIndex index(s.V, s.F);
  EXPECT_TRUE(index.segment_blocked(Eigen::RowVector3d(0.5, 0.25, 1), Eigen::RowVector3d(0.5, 0.25, -1)));
  EXPECT_TRUE(index.segment_blocked(Eigen::RowVector3d(0.9, 0.9, 1), Eigen::RowVector3d(0.1, 0.1, -1)));
  EXPECT_FALSE(index.segment_blocked(Eigen::RowVector3d(2, 2, 1), Eigen::RowVector3d(2, 2, -1)));
  EXPECT_FALSE(index.segment_blocked(Eigen::RowVector3d(0.5, 0.25, 1), Eigen::RowVector3d(0.5, 0.25, 0.01)));
}

TEST(SurfaceIndex, PointsBeyondAnOuterEdgeLandOnTheBoundaryAndTheDiagonalDoesNot) {
  const Square s;
  const SurfaceIndex index(s.V, s.F);
  const SurfacePoint outside = index.closest(Eigen::RowVector3d(1.5, 0.5, 0.1));
  EXPECT_NEAR((outside.point - Eigen::RowVector3d(1, 0.5, 0)).norm(), 0, 1e-12);
  EXPECT_TRUE(outside.on_boundary);
  const SurfacePoint corner = index.closest(Eigen::RowVector3d(-1, -1, 0));
  EXPECT_TRUE(corner.on_boundary);
  // Just above the inner diagonal: interior.
  const SurfacePoint diagonal = index.closest(Eigen::RowVector3d(0.5, 0.5, 0.3));
  EXPECT_FALSE(diagonal.on_boundary);
  EXPECT_EQ(boundary_edges(s.F).size(), 4u);
  EXPECT_EQ(std::count(index.boundary_vertices().begin(), index.boundary_vertices().end(), true), 4);
}

TEST(SurfaceIndex, ManyQueriesOnThreadsEqualOneByOne) {
  const Square s;
  const SurfaceIndex index(s.V, s.F);
  Vertices q(50, 3);
  for (int i = 0; i < 50; ++i) q.row(i) << 0.05 * i - 0.5, 0.03 * i, 0.1 * (i % 7) - 0.3;
  const std::vector<SurfacePoint> all = index.closest_all(q, 2);
  for (int i = 0; i < 50; ++i) {
    const SurfacePoint one = index.closest(q.row(i));
    EXPECT_EQ(all[static_cast<size_t>(i)].face, one.face);
    EXPECT_EQ(all[static_cast<size_t>(i)].point, one.point);
  }
}

TEST(SurfaceIndex, ASurfaceWithoutFacesIsRefused) {
  EXPECT_THROW(SurfaceIndex(Vertices::Zero(3, 3), Faces(0, 3)), InputError);
}

}  // namespace
}  // namespace ledvae
