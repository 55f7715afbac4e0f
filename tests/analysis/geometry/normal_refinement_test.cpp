#include "analysis/geometry/normal_refinement.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "analysis/geometry/normals.h"
#include "test_support.h"

namespace ledvae {
namespace {

// A unit sphere refined onto a sphere of radius 1.05 (another tessellation): every vertex reaches the
// scan surface, and it moved along its own normal only (no sliding), whatever the smoothness.
TEST(NormalRefinement, AnInflatedSphereIsReachedAlongTheNormalsOnly) {
  const Mesh start = testing::octahedron_sphere(1.0, Eigen::RowVector3d::Zero(), 3);
  const Mesh scan_mesh = testing::octahedron_sphere(1.05, Eigen::RowVector3d::Zero(), 5);
  const SurfaceIndex scan(scan_mesh.V, scan_mesh.F);
  const NicpResult r = refine_along_normals(start, scan, NormalRefinementOptions());
  const Vertices normals = vertex_normals(start.V, start.F);
  for (Eigen::Index i = 0; i < start.V.rows(); ++i) {
    const Eigen::RowVector3d moved = r.V.row(i) - start.V.row(i);
    EXPECT_LT(moved.cross(normals.row(i)).norm(), 1e-12) << i;
    EXPECT_TRUE(r.supported[static_cast<size_t>(i)]);
  }
  EXPECT_LT(r.distance.maxCoeff(), 2e-3);  // the scan's own facets are 1.4e-3 inside its sphere at most
}

// Where the scan has a hole (the cap z > 0.6 removed) its vertices are unsupported and the smooth field
// carries the rim's offset in, weakly pulled back to the start: between the start and the rim's offset
// (a smooth field's maximum principle); elsewhere they reach the scan.
TEST(NormalRefinement, VerticesOverAHoleAreUnsupportedAndFilledBetweenTheStartAndTheRim) {
  const Mesh start = testing::octahedron_sphere(1.0, Eigen::RowVector3d::Zero(), 3);
  const Mesh full = testing::octahedron_sphere(1.05, Eigen::RowVector3d::Zero(), 5);
  std::vector<Eigen::RowVector3i> kept;
  for (Eigen::Index f = 0; f < full.F.rows(); ++f)
    if ((full.V.row(full.F(f, 0)) + full.V.row(full.F(f, 1)) + full.V.row(full.F(f, 2)))[2] / 3 < 0.6) kept.push_back(full.F.row(f));
  Faces F(static_cast<Eigen::Index>(kept.size()), 3);
  for (size_t k = 0; k < kept.size(); ++k) F.row(static_cast<Eigen::Index>(k)) = kept[k];
  const SurfaceIndex scan(full.V, F);
  NormalRefinementOptions o;
  o.min_cutoff = 0.2;
  const NicpResult r = refine_along_normals(start, scan, o);
  int top = 0;
  for (Eigen::Index i = 0; i < start.V.rows(); ++i) {
    const double radius = r.V.row(i).norm();
    if (start.V(i, 2) > 0.9) {
      ++top;
      EXPECT_FALSE(r.supported[static_cast<size_t>(i)]);
      EXPECT_GT(radius, 1.0) << i;
      EXPECT_LT(radius, 1.05 + 1e-3) << i;
    } else if (start.V(i, 2) < 0.3) {
      EXPECT_NEAR(radius, 1.05, 2e-3) << i;
    }
  }
  EXPECT_GT(top, 5);
}

}  // namespace
}  // namespace ledvae
