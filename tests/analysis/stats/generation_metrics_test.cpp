#include "analysis/stats/generation_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "analysis/core/random.h"

namespace ledvae {
namespace {

PointCloud gaussian_cloud(Rng& rng, int points, double scale, const Eigen::RowVector3d& centre = Eigen::RowVector3d::Zero()) {
  PointCloud c(points, 3);
  for (int i = 0; i < points; ++i)
    for (int a = 0; a < 3; ++a) c(i, a) = centre[a] + scale * rng.normal();
  return c;
}

// The definition, in double, one direction at a time.
double chamfer_by_definition(const PointCloud& a, const PointCloud& b) {
  auto one_way = [](const PointCloud& from, const PointCloud& to) {
    double sum = 0;
    for (Eigen::Index i = 0; i < from.rows(); ++i) sum += (to.rowwise() - from.row(i)).rowwise().squaredNorm().minCoeff();
    return sum / static_cast<double>(from.rows());
  };
  return one_way(a, b) + one_way(b, a);
}

TEST(Chamfer, TheFastKernelEqualsTheDefinitionForCloudsOfAnySize) {
  Rng rng(3);
  for (int trial = 0; trial < 6; ++trial) {
    const PointCloud a = gaussian_cloud(rng, 37 + 11 * trial, 1.0), b = gaussian_cloud(rng, 53 + 7 * trial, 1.3, {0.4, 0, 0});
    const double exact = chamfer_by_definition(a, b);
    EXPECT_NEAR(chamfer_distance(a, b), exact, 1e-5 * exact);
    EXPECT_NEAR(chamfer_distance(b, a), exact, 1e-5 * exact);
  }
  const PointCloud a = gaussian_cloud(rng, 20, 1.0);
  EXPECT_EQ(chamfer_distance(a, a), 0.0);
}

TEST(Chamfer, MatricesHoldEveryPairOnAnyNumberOfThreads) {
  Rng rng(4);
  std::vector<PointCloud> rows, cols;
  for (int i = 0; i < 5; ++i) rows.push_back(gaussian_cloud(rng, 30 + i, 1.0 + 0.1 * i));
  for (int i = 0; i < 4; ++i) cols.push_back(gaussian_cloud(rng, 25 + i, 0.8));
  const Eigen::MatrixXd cross = chamfer_matrix(rows, cols, false, 2);
  const Eigen::MatrixXd same = chamfer_matrix(rows, rows, true, 3);
  ASSERT_EQ(cross.rows(), 5);
  ASSERT_EQ(cross.cols(), 4);
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 4; ++j) EXPECT_NEAR(cross(i, j), chamfer_by_definition(rows[i], cols[j]), 1e-5 * cross(i, j));
    for (int j = 0; j < 5; ++j) EXPECT_NEAR(same(i, j), i == j ? 0.0 : chamfer_by_definition(rows[i], rows[j]), 1e-5 * same(i, j));
  }
  EXPECT_EQ(cross, chamfer_matrix(rows, cols, false, 1));
}

// Shapes: Gaussian clouds whose size is the "shape" (a random scale per cloud).
std::vector<PointCloud> shapes(Rng& rng, int n, double scale_low, double scale_high, const Eigen::RowVector3d& centre = Eigen::RowVector3d::Zero()) {
  std::vector<PointCloud> out;
  for (int i = 0; i < n; ++i) out.push_back(gaussian_cloud(rng, 24, scale_low + (scale_high - scale_low) * rng.uniform(), centre));
  return out;
}

TEST(GenerationMetrics, AGeneratedSetThatCopiesTheReferencesHasMmdZeroCoverageOneJsdZero) {
  Rng rng(5);
  const std::vector<PointCloud> refs = shapes(rng, 40, 0.1, 0.3);
  const Eigen::MatrixXd rr = chamfer_matrix(refs, refs, true, 2);
  EXPECT_EQ(minimum_matching_distance(rr), 0.0);
  EXPECT_EQ(coverage(rr), 1.0);
  EXPECT_NEAR(jensen_shannon_divergence(refs, refs), 0.0, 1e-12);
  // Every element's nearest is its copy in the other set, so 1-NNA misclassifies all (Delta = 50 %).
  EXPECT_EQ(one_nearest_neighbour_accuracy(rr, rr, rr), 0.0);
}

TEST(GenerationMetrics, TwoDrawsOfOneDistributionGiveOneNnaNearHalf) {
  Rng rng(6);
  const std::vector<PointCloud> refs = shapes(rng, 300, 0.1, 0.3), samples = shapes(rng, 300, 0.1, 0.3);
  const Eigen::MatrixXd rs = chamfer_matrix(refs, samples, false, 2);
  const double accuracy =
      one_nearest_neighbour_accuracy(chamfer_matrix(refs, refs, true, 2), rs, chamfer_matrix(samples, samples, true, 2));
  EXPECT_NEAR(accuracy, 0.5, 0.06);
  EXPECT_GT(coverage(rs), 0.25);  // nearest-neighbour matching covers about 1 - 1/e of the references
}

TEST(GenerationMetrics, WellSeparatedSetsAreToldApartAndCoverLittle) {
  Rng rng(7);
  const std::vector<PointCloud> refs = shapes(rng, 50, 0.1, 0.2), samples = shapes(rng, 50, 0.1, 0.2, {3, 0, 0});
  const Eigen::MatrixXd rs = chamfer_matrix(refs, samples, false, 2);
  EXPECT_EQ(one_nearest_neighbour_accuracy(chamfer_matrix(refs, refs, true, 2), rs, chamfer_matrix(samples, samples, true, 2)), 1.0);
  EXPECT_LE(coverage(rs), 0.1);  // every sample's nearest reference is one of the largest few
  EXPECT_GT(minimum_matching_distance(rs), 10 * minimum_matching_distance(chamfer_matrix(refs, shapes(rng, 50, 0.1, 0.2), false, 2)));
}

// By hand, from the standard definitions and the authors' code's: CD(s0,r0)=1, CD(s0,r1)=4, CD(s1,r0)=2, CD(s1,r1)=3; CD(r0,r1)=2.5; CD(s0,s1)=10.
// Standard: MMD = mean over refs of the nearest sample = (1 + 3)/2 = 2; COV: s0 -> r0, s1 -> r0, 1 of 2.
// Code: MMD = mean over samples of the nearest ref = (1 + 2)/2 = 1.5; COV: r0 -> s0, r1 -> s1, 2 of 2.
// 1-NNA standard: r0 -> s0 (1) wrong, r1 -> r0 (2.5 < 3, 4) right, s0 -> r0 wrong, s1 -> r0 wrong: 1/4.
// 1-NNA code, cross block X = M_sr: r0 row (inf, 2.5, 1, 4) -> s0 wrong, r1 row (2.5, inf, 2, 3) -> s0
// wrong, s0 row (1, 2, inf, 10) -> r0 wrong, s1 row (4, 3, 10, inf) -> r1 wrong: 0/4.
TEST(GenerationMetrics, TheReferenceProtocolReproducesValuesComputedByHand) {
  Eigen::MatrixXd sample_by_ref(2, 2), rr(2, 2), ss(2, 2);
  sample_by_ref << 1, 4, 2, 3;
  rr << 0, 2.5, 2.5, 0;
  ss << 0, 10, 10, 0;
  const Eigen::MatrixXd ref_by_sample = sample_by_ref.transpose();
  EXPECT_DOUBLE_EQ(minimum_matching_distance(ref_by_sample), 2.0);
  EXPECT_DOUBLE_EQ(coverage(ref_by_sample), 0.5);
  const ReferenceMmdCov code = mmd_coverage_reference_protocol(sample_by_ref);
  EXPECT_DOUBLE_EQ(code.mmd, 1.5);
  EXPECT_DOUBLE_EQ(code.coverage, 1.0);
  EXPECT_DOUBLE_EQ(one_nearest_neighbour_accuracy(rr, ref_by_sample, ss), 0.25);
  EXPECT_DOUBLE_EQ(one_nearest_neighbour_accuracy_reference_protocol(rr, sample_by_ref, ss), 0.0);
}

// The JSD by its definition: every point to the nearest kept cell by a search over all of them.
double jsd_by_definition(const std::vector<PointCloud>& a, const std::vector<PointCloud>& b, int resolution) {
  std::vector<Eigen::RowVector3d> cells;
  const double h = 1.0 / (resolution - 1);
  for (int i = 0; i < resolution; ++i)
    for (int j = 0; j < resolution; ++j)
      for (int k = 0; k < resolution; ++k) {
        const Eigen::RowVector3d c(i * h - 0.5, j * h - 0.5, k * h - 0.5);
        if (c.norm() <= 0.5) cells.push_back(c);
      }
  auto histogram = [&](const std::vector<PointCloud>& set) {
    Eigen::VectorXd counts = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(cells.size()));
    for (const PointCloud& c : set)
      for (Eigen::Index p = 0; p < c.rows(); ++p) {
        size_t best = 0;
        for (size_t q = 1; q < cells.size(); ++q)
          if ((cells[q] - c.row(p)).squaredNorm() < (cells[best] - c.row(p)).squaredNorm()) best = q;
        counts[static_cast<Eigen::Index>(best)] += 1;
      }
    return Eigen::VectorXd(counts / counts.sum());
  };
  const Eigen::VectorXd p = histogram(a), q = histogram(b), m = 0.5 * (p + q);
  auto kl = [](const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
    double s = 0;
    for (Eigen::Index i = 0; i < x.size(); ++i)
      if (x[i] > 0) s += x[i] * std::log2(x[i] / y[i]);
    return s;
  };
  return 0.5 * (kl(p, m) + kl(q, m));
}

TEST(GenerationMetrics, JsdEqualsItsDefinitionForPointsInsideAndFarOutsideTheSphere) {
  Rng rng(8);
  std::vector<PointCloud> a, b;
  for (int i = 0; i < 3; ++i) a.push_back(gaussian_cloud(rng, 200, 0.2));
  for (int i = 0; i < 3; ++i) b.push_back(gaussian_cloud(rng, 200, 0.6, {0.3, 0, 0}));  // many beyond radius 0.5
  for (int resolution : {9, 28}) {
    const double expected = jsd_by_definition(a, b, resolution);
    EXPECT_GT(expected, 0.05);
    EXPECT_NEAR(jensen_shannon_divergence(a, b, resolution), expected, 1e-12) << resolution;
  }
}

TEST(GenerationMetrics, JsdOfDisjointOccupancyIsOneBit) {
  PointCloud left(1, 3), right(1, 3);
  left << -0.3, 0, 0;
  right << 0.3, 0, 0;
  EXPECT_NEAR(jensen_shannon_divergence({left}, {right}), 1.0, 1e-12);
}

TEST(GenerationMetrics, NormalisingPutsTheReferencesInTheGridSphereAndMovesSamplesAlike) {
  Rng rng(9);
  std::vector<PointCloud> refs = {gaussian_cloud(rng, 50, 30.0, {100, -20, 5})}, samples = {gaussian_cloud(rng, 50, 60.0, {100, -20, 5})};
  const PointCloud before = samples[0];
  normalise_to_unit_sphere(samples, refs);
  EXPECT_NEAR(refs[0].rowwise().norm().maxCoeff(), 0.5, 1e-12);
  EXPECT_LT(refs[0].colwise().mean().norm(), 1e-12);
  // One similarity for both: distances within the samples shrink by the same factor as the references'.
  const double factor = (samples[0].row(0) - samples[0].row(1)).norm() / (before.row(0) - before.row(1)).norm();
  EXPECT_NEAR((samples[0].row(2) - samples[0].row(3)).norm(), factor * (before.row(2) - before.row(3)).norm(), 1e-12);
}

}  // namespace
}  // namespace ledvae
