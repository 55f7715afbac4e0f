#include "workflows/register.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "test_support.h"

namespace ledvae {
namespace {

// Six vertices in two regions; the hand computation: region a has 2 of 3 vertices supported at 0.1 and
// 0.3 units (median, upper for an even count: 0.3 -> 3 mm at 10 mm per unit), region b 1 of 3 at 0.05.
TEST(RegionReliability, SupportShareAndMedianDistancePerRegionAgainstTheFlags) {
  Registration fit;
  fit.distance = (Eigen::VectorXd(6) << 0.1, 0.3, 2.0, 0.05, 0.2, 0.2).finished();
  fit.supported = {true, true, false, true, false, false};
  const std::vector<std::pair<std::string, std::vector<int>>> regions = {{"a", {0, 1, 2}}, {"b", {3, 4, 5}}, {"empty", {}}};
  const std::vector<RegionReliability> r = region_reliability(fit, regions, 10.0, 4.0, 0.6);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].region, "a");
  EXPECT_EQ(r[0].vertices, 3);
  EXPECT_DOUBLE_EQ(r[0].support_share, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(r[0].distance_median, 3.0);
  EXPECT_TRUE(r[0].reliable);  // 67 % >= 60 %, 3 mm <= 4 mm
  EXPECT_DOUBLE_EQ(r[1].support_share, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(r[1].distance_median, 0.5);
  EXPECT_FALSE(r[1].reliable);  // too little of it seen
  EXPECT_FALSE(r[2].reliable);  // nothing to vouch for
  EXPECT_FALSE(region_reliability(fit, regions, 10.0, 2.0, 0.6)[0].reliable);  // 3 mm above a 2 mm flag
  // A poor fit as a whole (its median surface distance 5 mm, above the 4 mm flag) vouches for no region, not
  // even one lying on the scan (scripts/change_calibration.sh met such fits: whole-fit medians of 1.1 and
  // 1.6 mm while back, jaw or cranium stayed below the 1 mm flag, the two registered meshes 5 mm apart).
  fit.distance_median = 0.5;
  EXPECT_FALSE(region_reliability(fit, regions, 10.0, 4.0, 0.6)[0].reliable);
  fit.distance_median = 0.39;
  EXPECT_TRUE(region_reliability(fit, regions, 10.0, 4.0, 0.6)[0].reliable);
}

// Landmark errors: a rigid motion of the mesh changes nothing; a landmark moved by d along its own
// direction from the centroid shows up in its error (the fit spreads part of it over the others).
TEST(LandmarkErrors, ARigidMotionIsFreeAndAMovedLandmarkIsSeen) {
  Vertices mesh(5, 3);
  mesh << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1;
  LandmarkPairs pairs;
  pairs.template_vertices = {0, 1, 2, 3, 4};
  pairs.names = {"a", "b", "c", "d", "e"};
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  pairs.scan_points = (mesh * turn.transpose()).rowwise() + Eigen::RowVector3d(5, -2, 1);
  EXPECT_LT(landmark_errors(mesh, pairs).maxCoeff(), 1e-12);
  pairs.scan_points = 2 * mesh;  // twice the size: a rigid fit cannot take it, a similarity fit can
  EXPECT_GT(landmark_errors(mesh, pairs).mean(), 0.3);
  EXPECT_LT(landmark_errors(mesh, pairs, true).maxCoeff(), 1e-12);
  pairs.scan_points = mesh;
  pairs.scan_points(4, 0) += 0.5;
  const Eigen::VectorXd e = landmark_errors(mesh, pairs);
  Eigen::Index worst = 0;
  e.maxCoeff(&worst);
  EXPECT_EQ(worst, 4);
  EXPECT_GT(e[4], 0.25);
}

}  // namespace
}  // namespace ledvae
