#include "analysis/synthetic/raw_scan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include "test_support.h"

namespace ledvae {
namespace {

// A head with an eyeball inside it: the outer sphere's faces first, then the inner one's.
Mesh nested_spheres(bool inward_winding = false) {
  const Mesh outer = testing::octahedron_sphere(1.0, Eigen::RowVector3d::Zero(), 3), inner = testing::octahedron_sphere(0.4, Eigen::RowVector3d(0.3, 0, 0), 3);
  Mesh m;
  m.V.resize(outer.V.rows() + inner.V.rows(), 3);
  m.V << outer.V, inner.V;
  m.F.resize(outer.F.rows() + inner.F.rows(), 3);
  m.F << outer.F, (inner.F.array() + static_cast<int>(outer.V.rows())).matrix();
  if (inward_winding) m.F.col(1).swap(m.F.col(2));
  return m;
}

TEST(VisibleFaces, CamerasAllAroundSeeTheWholeOutsideAndNothingInside) {
  for (const bool inward : {false, true}) {
    const Mesh m = nested_spheres(inward);
    const Eigen::Index outer_faces = m.F.rows() / 2;
    const std::vector<bool> seen = visible_faces(m, 20);
    EXPECT_EQ(std::count(seen.begin(), seen.begin() + outer_faces, true), outer_faces) << "inward winding " << inward;
    EXPECT_EQ(std::count(seen.begin() + outer_faces, seen.end(), true), 0) << "inward winding " << inward;
  }
}

TEST(VisibleFaces, OneCameraSeesAboutTheHalfOfASphereThatFacesIt) {
  const Mesh m = testing::octahedron_sphere(1.0, Eigen::RowVector3d::Zero(), 4);
  // The lattice's one point is on the equator at +x: the camera sits on the +x axis, 2 diagonals out.
  const std::vector<bool> seen = visible_faces(m, 1);
  int faces_towards = 0, seen_towards = 0, seen_away = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const double x = (m.V(m.F(f, 0), 0) + m.V(m.F(f, 1), 0) + m.V(m.F(f, 2), 0)) / 3;
    if (x > 0.4) ++faces_towards, seen_towards += seen[static_cast<size_t>(f)];
    if (x < 0) seen_away += seen[static_cast<size_t>(f)];
  }
  EXPECT_GT(faces_towards, 100);
  EXPECT_EQ(seen_towards, faces_towards);
  EXPECT_EQ(seen_away, 0);
}

TEST(VisibleFaces, ZeroViewsKeepEveryFaceOfTheSimulatedScan) {
  const Mesh m = nested_spheres();
  ScanSimulation all;
  all.vertices = 0;
  all.shuffle = false;
  EXPECT_EQ(simulate_scan(m, all).scan.F.rows(), m.F.rows());
  ScanSimulation camera = all;
  camera.views = 20;
  const Mesh seen = simulate_scan(m, camera).scan;
  EXPECT_EQ(seen.F.rows(), m.F.rows() / 2);
  EXPECT_NEAR(seen.V.rowwise().norm().minCoeff(), 1.0, 1e-9);  // only the outer sphere is left
}

}  // namespace
}  // namespace ledvae
