#include "analysis/geometry/alignment.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "analysis/core/errors.h"

namespace ledvae {
namespace {

TEST(Procrustes, RecoversAKnownSimilarity) {
  Vertices y = Vertices::Random(50, 3);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.2, 1, -0.3).normalized()).toRotationMatrix();
  const Vertices x = ((y * R.transpose()) * 2.5).rowwise() + Eigen::RowVector3d(1, 2, 3);
  const Alignment a = procrustes(x, y, true);
  EXPECT_NEAR(a.scale, 0.4, 1e-12);
  EXPECT_LT(a.rms_after, 1e-12);
  EXPECT_LT((a.rotation - R.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  const Alignment rigid = procrustes(x, y, false);
  EXPECT_EQ(rigid.scale, 1.0);
  EXPECT_GT(rigid.rms_after, 0.1);
}

// The RMS distance to the centroid: sqrt(3) for the corners of the cube [-1, 1]^3 wherever it stands,
// times the scale; it does not depend on the points' order.
TEST(VertexSpread, IsTheRmsDistanceToTheCentroid) {
  Vertices cube(8, 3);
  for (int i = 0; i < 8; ++i) cube.row(i) << (i & 1 ? 1 : -1), (i & 2 ? 1 : -1), (i & 4 ? 1 : -1);
  EXPECT_NEAR(vertex_spread(cube), std::sqrt(3.0), 1e-15);
  const Vertices moved = (cube * 2.5).rowwise() + Eigen::RowVector3d(100, -3, 7);
  EXPECT_NEAR(vertex_spread(moved), 2.5 * std::sqrt(3.0), 1e-12);
  EXPECT_EQ(vertex_spread(cube.colwise().reverse()), vertex_spread(cube));
  EXPECT_EQ(vertex_spread(Vertices::Constant(4, 3, 2.0)), 0.0);
}

TEST(AlignMode, NamesRoundTripAndABadOneIsRefusedListingThem) {
  for (AlignMode m : {AlignMode::None, AlignMode::Rigid, AlignMode::Similarity}) EXPECT_EQ(parse_align_mode(align_mode_name(m)), m);
  try {
    parse_align_mode("affine");
    FAIL() << "accepted";
  } catch (const UsageError& e) {
    EXPECT_STREQ(e.what(), "--align 'affine': expected none, rigid or similarity");
  }
}

}  // namespace
}  // namespace ledvae
