#include "analysis/shape/linear_readout.h"

#include <gtest/gtest.h>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"

namespace ledvae {
namespace {

Eigen::MatrixXd gaussian(int rows, int cols, std::uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) m(i, j) = rng.normal();
  return m;
}

// Shapes that are an affine function of the features are read out exactly; features independent of
// the shapes read out the training mean, whose error is the distance to the mean (ratio near 1).
TEST(LinearReadout, ExactForAffineShapesAndNearOneForUnrelatedFeatures) {
  const Eigen::MatrixXd map = gaussian(4, 30, 1), offset = gaussian(1, 30, 2);
  const Eigen::MatrixXd z_train = gaussian(200, 4, 3), z_test = gaussian(50, 4, 4);
  const Eigen::MatrixXd d_train = (z_train * map).rowwise() + offset.row(0), d_test = (z_test * map).rowwise() + offset.row(0);
  EXPECT_LT(linear_readout(z_train, d_train, z_test, d_test).relative, 1e-10);
  const Eigen::MatrixXd shapes_train = gaussian(400, 30, 5), shapes_test = gaussian(100, 30, 6);
  const ReadoutError unrelated = linear_readout(gaussian(400, 4, 7), shapes_train, gaussian(100, 4, 8), shapes_test);
  EXPECT_GT(unrelated.relative, 0.97);
  EXPECT_LT(unrelated.relative, 1.05);
}

// The mean per-mesh mean vertex distance, by hand: one test mesh of two vertices, read out as zero.
TEST(LinearReadout, ErrorIsTheMeanVertexDistance) {
  Eigen::MatrixXd z_train(3, 1), d_train = Eigen::MatrixXd::Zero(3, 6), z_test(1, 1), d_test(1, 6);
  z_train << -1, 0, 1;
  z_test << 0;
  d_test << 3, 4, 0, 0, 0, 1;  // |(3,4,0)| = 5, |(0,0,1)| = 1
  const ReadoutError e = linear_readout(z_train, d_train, z_test, d_test);
  EXPECT_NEAR(e.mean_vertex_error, 3.0, 1e-12);
  EXPECT_NEAR(e.mean_distance_to_mean, 3.0, 1e-12);
}

// PCA with as many components as the rank of the centred training shapes reconstructs shapes of the
// same span exactly, and its axes give uncorrelated scores of decreasing variance.
TEST(PrincipalScores, FullRankReconstructsTheSpanAndScoresDecrease) {
  const Eigen::MatrixXd basis = gaussian(5, 42, 9);
  const Eigen::MatrixXd d_train = gaussian(100, 5, 10) * basis, d_test = gaussian(20, 5, 11) * basis;
  const PrincipalScores s = principal_scores(d_train, d_test, 5);
  EXPECT_LT(linear_readout(s.train, d_train, s.test, d_test).relative, 1e-9);
  const Eigen::MatrixXd covariance = s.train.transpose() * s.train;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      if (i != j) EXPECT_NEAR(covariance(i, j) / std::sqrt(covariance(i, i) * covariance(j, j)), 0.0, 1e-9);
  for (int i = 0; i + 1 < 5; ++i) EXPECT_GE(covariance(i, i), covariance(i + 1, i + 1));
  EXPECT_GT(linear_readout(principal_scores(d_train, d_test, 2).train, d_train, principal_scores(d_train, d_test, 2).test, d_test).relative,
            0.1);
}

TEST(LinearReadout, TooFewTrainingMeshesAreRefused) {
  EXPECT_THROW(linear_readout(gaussian(3, 4, 1), gaussian(3, 6, 2), gaussian(2, 4, 3), gaussian(2, 6, 4)), InputError);
  EXPECT_THROW(principal_scores(gaussian(3, 6, 2), gaussian(2, 6, 4), 3), InputError);
}

}  // namespace
}  // namespace ledvae
