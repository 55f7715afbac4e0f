#include "analysis/geometry/feature_refinement.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "analysis/geometry/alignment.h"
#include "analysis/synthetic/phantom.h"
#include "analysis/synthetic/raw_scan.h"
#include "test_support.h"

namespace ledvae {
namespace {

// On a sphere of radius rho the points within (Euclidean) r of p form a cap of height r^2 / (2 rho), whose
// area centroid lies half that deep: h_r = r / (4 rho) everywhere.
TEST(ShapeDescriptors, OnASphereTheHeightAboveTheLocalSurfaceIsROverFourRho) {
  const double rho = 2.0;
  const Mesh sphere = testing::octahedron_sphere(rho, Eigen::RowVector3d(0.3, -1, 2), 6);
  const std::vector<double> radii = {0.2, 0.5, 1.0};
  const Eigen::MatrixXd h = shape_descriptors(sphere, radii, 2);
  for (int k = 0; k < 3; ++k) {
    const double expected = radii[static_cast<size_t>(k)] / (4 * rho);
    EXPECT_NEAR(h.col(k).mean(), expected, 0.03 * expected) << "radius " << radii[static_cast<size_t>(k)];
    EXPECT_LT((h.col(k).array() - expected).abs().maxCoeff(), 0.25 * expected) << "radius " << radii[static_cast<size_t>(k)];
  }
  // Turned inside out (the winding reversed), a sphere is a bowl: the heights change sign.
  Mesh inside_out = sphere;
  inside_out.F.col(1).swap(inside_out.F.col(2));
  EXPECT_NEAR(shape_descriptors(inside_out, radii, 1).col(1).mean(), -h.col(1).mean(), 1e-12);
}

FeatureRefinementOptions phantom_options() {  // the phantom is in decimetres: 4, 8, 16 mm and 8, 5, 3 mm
  FeatureRefinementOptions o;
  o.radii = {0.04, 0.08, 0.16};
  o.search_radii = {0.08, 0.05, 0.03};
  o.min_cutoff = 0.02;
  o.threads = 2;
  return o;
}

double mean_distance(const Vertices& a, const Vertices& b) { return (a - b).rowwise().norm().mean(); }

// The phantom head slid 3 mm sideways and 2 mm down over its own re-meshed surface: its shape says where
// each vertex belongs, and the refinement brings the face back (the closest points alone keep the slide).
TEST(FeatureRefinement, AHeadSlidAlongItsOwnSurfaceComesBackToItsVertices) {
  const Phantom p = make_phantom(6000);
  const Mesh scan = remesh_isotropic(p.mesh, 20000);
  const SurfaceIndex surface(scan.V, scan.F);
  Mesh start = p.mesh;
  start.V.rowwise() += Eigen::RowVector3d(0.03, -0.02, 0);
  const NicpResult refined = refine_by_features(start, scan, surface, phantom_options());
  std::vector<bool> face(static_cast<size_t>(p.mesh.V.rows()));  // the front, where the features are
  for (Eigen::Index i = 0; i < p.mesh.V.rows(); ++i) face[static_cast<size_t>(i)] = p.mesh.V(i, 2) > 0.3;
  double before = 0, after = 0;
  int count = 0;
  for (Eigen::Index i = 0; i < p.mesh.V.rows(); ++i)
    if (face[static_cast<size_t>(i)]) {
      before += (start.V.row(i) - p.mesh.V.row(i)).norm();
      after += (refined.V.row(i) - p.mesh.V.row(i)).norm();
      ++count;
    }
  ASSERT_GT(count, 100);
  EXPECT_LT(after / count, 0.5 * before / count) << "before " << before / count << ", after " << after / count;
  // Deterministic: the same inputs give the same vertices.
  EXPECT_EQ(refine_by_features(start, scan, surface, phantom_options()).V, refined.V);
}

// A sphere turned about its centre slides along itself, and no point of a sphere looks different from
// another: with nothing to match, the field stays where the closest points put it.
TEST(FeatureRefinement, OnAFeaturelessSurfaceNothingIsInvented) {
  const Mesh scan = testing::octahedron_sphere(1.0, Eigen::RowVector3d::Zero(), 6);
  Mesh start = testing::octahedron_sphere(1.0, Eigen::RowVector3d::Zero(), 4);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  start.V = start.V * turn.transpose();
  const SurfaceIndex surface(scan.V, scan.F);
  FeatureRefinementOptions o;
  o.radii = {0.05, 0.1, 0.2};
  o.search_radii = {0.1, 0.06, 0.04};
  const NicpResult refined = refine_by_features(start, scan, surface, o);
  EXPECT_LT((refined.V - start.V).rowwise().norm().maxCoeff(), 0.01);
  EXPECT_LT(mean_distance(refined.V, start.V), 0.003);
}

TEST(FeatureRefinement, MismatchedOptionListsAreRefused) {
  const Mesh sphere = testing::octahedron_sphere(1.0, Eigen::RowVector3d::Zero(), 2);
  const SurfaceIndex surface(sphere.V, sphere.F);
  FeatureRefinementOptions o;
  o.radii = {0.1};
  o.search_radii = {0.1, 0.05};
  o.smoothness = {10};
  EXPECT_NE(testing::input_error_of([&] { refine_by_features(sphere, sphere, surface, o); }).find("one smoothness per search radius"),
            std::string::npos);
}

}  // namespace
}  // namespace ledvae
