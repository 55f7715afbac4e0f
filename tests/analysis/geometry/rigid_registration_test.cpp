#include "analysis/geometry/rigid_registration.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "analysis/synthetic/phantom.h"
#include "analysis/synthetic/raw_scan.h"

namespace ledvae {
namespace {

double rotation_angle_degrees(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle() * 180 / M_PI; }

TEST(Icp, FromTheIdentityAnExactCopyStaysAtTheIdentity) {
  const Mesh head = make_phantom(3000).mesh;
  const SurfaceIndex surface(head.V, head.F);
  IcpOptions o;
  o.with_scale = false;
  const IcpResult r = icp(head.V, Vertices(), surface, Alignment(), o);
  EXPECT_LT(rotation_angle_degrees(r.transform.rotation), 1e-6);
  EXPECT_LT(r.transform.translation.norm(), 1e-9);
  EXPECT_NEAR(r.inlier_share, 1.0, 1e-12);
}

TEST(PoseSearch, RecoversAKnownMotionOfAReMeshedCroppedScanInAnyOrientation) {
  const Mesh head = make_phantom(3000).mesh;
  const SurfaceIndex surface(head.V, head.F);
  const double size = (head.V.rowwise() - head.V.colwise().mean()).rowwise().norm().mean();
  for (const Eigen::Vector3d degrees : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(30, 0, 0), Eigen::Vector3d(0, -30, 0),
                                        Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(25, -20, 15)}) {
    ScanSimulation s;
    s.vertices = 6000;
    s.crop_fraction = 0.1;
    s.holes = 2;
    s.hole_radius = 0.1 * size;
    s.rotation_degrees = degrees;
    s.translation = Eigen::RowVector3d(0.5, -0.2, 0.3) * size;
    const SimulatedScan scan = simulate_scan(head, s);
    PoseSearchOptions o;
    o.icp.with_scale = true;
    const IcpResult r = search_pose(scan.scan.V, Vertices(), surface, o);
    // The found pose undoes the motion: composed, they are the identity.
    const Alignment residual = compose(r.transform, scan.motion);
    EXPECT_LT(rotation_angle_degrees(residual.rotation), 0.5) << degrees.transpose();
    EXPECT_NEAR(residual.scale, 1.0, 0.01) << degrees.transpose();
    EXPECT_LT(r.median_distance, 0.01 * size) << degrees.transpose();
  }
}

}  // namespace
}  // namespace ledvae

