#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <random>

#include "analysis/core/errors.h"
#include "analysis/shape/shape_pca.h"
#include "test_support.h"

namespace ledvae {
namespace {

Eigen::MatrixXd gaussian(Eigen::Index rows, Eigen::Index cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n;
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = n(rng);
  return m;
}

TEST(ShapePca, GlobalPcaIsTheSvdOfTheCentredShapesAndReconstructsExactly) {
  const Eigen::Index n = 12, d = 3 * 20;
  const Eigen::MatrixXd shapes = gaussian(n, d, 3) * 0.1;
  const LinearShapeModel m = fit_global_pca(shapes, 15);  // rank 11 < 15: the last 4 columns are empty
  const Eigen::MatrixXd centred = shapes.rowwise() - shapes.colwise().mean();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred, Eigen::ComputeThinV);
  for (int k = 0; k < 11; ++k) {
    EXPECT_NEAR(m.variances[k], svd.singularValues()[k] * svd.singularValues()[k] / (n - 1), 1e-12) << k;
    const Eigen::VectorXd unit = m.basis.col(k) / std::sqrt(m.variances[k]);
    EXPECT_NEAR(std::abs(unit.dot(svd.matrixV().col(k))), 1.0, 1e-9) << k;  // the same axis up to sign
  }
  for (int k = 11; k < 15; ++k) {
    EXPECT_EQ(m.variances[k], 0.0);
    EXPECT_EQ(m.basis.col(k).norm(), 0.0);
  }
  const Eigen::MatrixXd codes = linear_codes(m, shapes);
  EXPECT_LT((linear_shapes(m, codes) - shapes).cwiseAbs().maxCoeff(), 1e-12);
  // Whitened: the training codes have unit variance and are uncorrelated.
  const Eigen::MatrixXd used = codes.leftCols(11);
  const Eigen::MatrixXd covariance = (used.transpose() * used) / static_cast<double>(n - 1);
  EXPECT_LT((covariance - Eigen::MatrixXd::Identity(11, 11)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(codes.rightCols(4).cwiseAbs().maxCoeff(), 0.0);
}

TEST(ShapePca, TruncatedPcaIsTheBestRankKReconstruction) {
  const Eigen::MatrixXd shapes = gaussian(30, 3 * 10, 5);
  const LinearShapeModel m = fit_global_pca(shapes, 4);
  const Eigen::MatrixXd centred = shapes.rowwise() - shapes.colwise().mean();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred);
  double discarded = 0;  // Eckart-Young: the error is the sum of the discarded squared singular values
  for (Eigen::Index k = 4; k < svd.singularValues().size(); ++k) discarded += svd.singularValues()[k] * svd.singularValues()[k];
  EXPECT_NEAR((linear_shapes(m, linear_codes(m, shapes)) - shapes).squaredNorm(), discarded, 1e-9 * discarded);
}

TEST(ShapePca, BundleReconstructsEachRegionFromItsOwnComponentsAndLeavesTheRestAtTheMean) {
  // 8 vertices: region 0 = {0, 1, 2}, region 1 = {4, 5, 6, 7}; vertex 3 belongs to none. Each region
  // moves in a 2-dimensional subspace of its own coordinates, so 2 components per region are exact.
  const Eigen::Index n = 9;
  const std::vector<std::vector<int>> regions = {{0, 1, 2}, {4, 5, 6, 7}};
  Eigen::MatrixXd shapes = Eigen::MatrixXd::Zero(n, 24);
  const Eigen::MatrixXd modes0 = gaussian(2, 9, 7), modes1 = gaussian(2, 12, 8), weights = gaussian(n, 4, 9);
  const Eigen::RowVectorXd base = gaussian(1, 24, 10);
  for (Eigen::Index i = 0; i < n; ++i) {
    shapes.row(i) = base;
    shapes.row(i).segment(0, 9) += weights.row(i).segment(0, 2) * modes0;
    shapes.row(i).segment(12, 12) += weights.row(i).segment(2, 2) * modes1;
    shapes(i, 9) += 0.1 * static_cast<double>(i);  // vertex 3 varies but belongs to no region
  }
  const LinearShapeModel m = fit_pca_bundle(shapes, regions, 2);
  ASSERT_EQ(m.latent_size(), 4);
  EXPECT_EQ(m.column_regions, (std::vector<int>{0, 0, 1, 1}));
  // Region 0's columns live on its vertices only, region 1's likewise.
  EXPECT_EQ(m.basis.block(9, 0, 15, 2).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(m.basis.block(0, 2, 12, 2).cwiseAbs().maxCoeff(), 0.0);
  const Eigen::MatrixXd rebuilt = linear_shapes(m, linear_codes(m, shapes));
  EXPECT_LT((rebuilt.leftCols(9) - shapes.leftCols(9)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((rebuilt.rightCols(12) - shapes.rightCols(12)).cwiseAbs().maxCoeff(), 1e-12);
  for (Eigen::Index i = 0; i < n; ++i) EXPECT_NEAR(rebuilt(i, 9), shapes.col(9).mean(), 1e-12);  // no region: the mean
  // A region's codes read its own vertices only.
  Eigen::MatrixXd moved = shapes;
  moved.rightCols(12).array() += 5.0;
  EXPECT_LT((linear_codes(m, moved).leftCols(2) - linear_codes(m, shapes).leftCols(2)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(ShapePca, DirectManipulationSolvesTheSelectedLatentsExactly) {
  const Eigen::MatrixXd shapes = gaussian(10, 3 * 6, 11);
  const LinearShapeModel m = fit_global_pca(shapes, 9);
  const Eigen::RowVectorXd start = Eigen::RowVectorXd::Zero(9);
  Eigen::RowVectorXd goal = start;
  goal[1] = 0.7;
  goal[4] = -1.2;
  const Vertices target_shape = unflatten_vertices(linear_shapes(m, goal));
  const std::vector<int> vertices = {0, 2, 5};  // 9 equations, 2 unknowns: the goal is the unique solution
  Vertices targets(3, 3);
  for (int i = 0; i < 3; ++i) targets.row(i) = target_shape.row(vertices[static_cast<size_t>(i)]);
  const Eigen::RowVectorXd z = fit_linear_vertices(m, start, vertices, targets, {1, 4});
  EXPECT_LT((z - goal).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_THROW(fit_linear_vertices(m, start, {0}, targets, {1}), UsageError);
}

TEST(ShapePca, FilesRoundTripAndInconsistentFilesAreRefused) {
  testing::ScratchDir dir;
  const LinearShapeModel m = fit_pca_bundle(gaussian(6, 3 * 5, 12), {{0, 1}, {3, 4}}, 2);
  write_linear_shape_model(dir.path() / "lm", m);
  const LinearShapeModel back = read_linear_shape_model(dir.path() / "lm");
  EXPECT_EQ(back.basis, m.basis);
  EXPECT_EQ(back.variances, m.variances);
  EXPECT_EQ(back.mean, m.mean);
  EXPECT_EQ(back.column_regions, m.column_regions);
  LinearShapeModel bad = m;
  bad.variances.conservativeResize(3);
  write_linear_shape_model(dir.path() / "bad", bad);
  EXPECT_THROW(read_linear_shape_model(dir.path() / "bad"), InputError);
  EXPECT_THROW(read_linear_shape_model(dir.path() / "missing"), InputError);
  EXPECT_THROW(fit_global_pca(gaussian(1, 6, 1), 2), InputError);
}

}  // namespace
}  // namespace ledvae
