#include "analysis/stats/disentanglement.h"

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <cmath>

#include "analysis/core/random.h"

namespace ledvae {
namespace {

Eigen::MatrixXd uniform_factors(Rng& rng, int n, int k) {
  Eigen::MatrixXd f(n, k);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < k; ++j) f(i, j) = rng.uniform();
  return f;
}

Eigen::MatrixXd random_rotation(Rng& rng, int k) {
  Eigen::MatrixXd g(k, k);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) g(i, j) = rng.normal();
  return Eigen::HouseholderQR<Eigen::MatrixXd>(g).householderQ();
}

TEST(MutualInformation, ACodeEqualToAnEvenlySpreadFactorCarriesItsWholeEntropy) {
  Eigen::MatrixXd f(4000, 1), noise(4000, 1);
  Rng rng(1);
  for (int i = 0; i < 4000; ++i) f(i, 0) = i % 20, noise(i, 0) = rng.uniform();
  Eigen::MatrixXd codes(4000, 2);
  codes << 3 * f, noise;
  const Eigen::MatrixXd mi = binned_mutual_information(codes, f, 20);
  EXPECT_NEAR(mi(0, 0), std::log(20.0), 1e-12);   // 20 equally filled bins
  EXPECT_LT(mi(1, 0), 0.1);  // independent: only the plug-in estimate's bias, about 19^2 / (2 n) nats
  EXPECT_NEAR(mutual_information_gap(codes, f), 1 - mi(1, 0) / std::log(20.0), 1e-12);
}

TEST(Mig, APermutationOfTheFactorsScoresNearOneAndARotationLow) {
  Rng rng(2);
  const Eigen::MatrixXd f = uniform_factors(rng, 5000, 6);
  Eigen::MatrixXd permuted(5000, 6);
  const int order[6] = {3, 0, 5, 1, 4, 2};
  for (int j = 0; j < 6; ++j) permuted.col(j) = (j + 1) * f.col(order[j]).array() - j;
  EXPECT_GT(mutual_information_gap(permuted, f), 0.95);
  const Eigen::MatrixXd rotated = (f.rowwise() - f.colwise().mean()) * random_rotation(rng, 6);
  EXPECT_LT(mutual_information_gap(rotated, f), 0.3);
}

TEST(Lasso, AnOrthonormalDesignGivesTheSoftThresholdedProjections) {
  // Columns orthogonal with unit variance: w_j = S(x_j' y / n, alpha) exactly.
  const int n = 8;
  Eigen::MatrixXd X(n, 2);
  X << 1, 1, -1, 1, 1, -1, -1, -1, 1, 1, -1, 1, 1, -1, -1, -1;
  Eigen::VectorXd y(n);
  y << 3, -1, 2, 0.5, 1, -2, 0, 1.5;
  y.array() -= y.mean();
  const double alpha = 0.3;
  const Eigen::VectorXd w = lasso_standardised(X, y, alpha);
  for (int j = 0; j < 2; ++j) {
    const double rho = X.col(j).dot(y) / n;
    const double expected = rho > alpha ? rho - alpha : rho < -alpha ? rho + alpha : 0.0;
    EXPECT_NEAR(w[j], expected, 1e-12);
  }
}

TEST(Dci, APermutationScoresOneARotationLowAndBothStayInformative) {
  Rng rng(3);
  const Eigen::MatrixXd f = uniform_factors(rng, 2000, 6);
  Eigen::MatrixXd permuted(2000, 6);
  const int order[6] = {2, 4, 0, 5, 3, 1};
  for (int j = 0; j < 6; ++j) permuted.col(j) = 2 * f.col(order[j]);
  const DciScores p = dci(permuted, f);
  EXPECT_GT(p.disentanglement, 0.99);
  EXPECT_GT(p.completeness, 0.99);
  EXPECT_GT(p.informativeness, 0.99);
  const DciScores r = dci(f * random_rotation(rng, 6), f);
  EXPECT_LT(r.disentanglement, 0.6);
  EXPECT_LT(r.completeness, 0.6);
  EXPECT_GT(r.informativeness, 0.99);  // a rotation loses nothing
}

TEST(Dci, RegionBlocksScoreOneWhenCodesMixOnlyWithinTheirRegion) {
  // Three regions of two factors; each region's two codes rotate its own two factors.
  Rng rng(4);
  const Eigen::MatrixXd f = uniform_factors(rng, 2000, 6);
  Eigen::MatrixXd codes(2000, 6);
  std::vector<int> group = {0, 0, 1, 1, 2, 2};
  for (int region = 0; region < 3; ++region) codes.middleCols(2 * region, 2) = f.middleCols(2 * region, 2) * random_rotation(rng, 2);
  const DciScores latent = dci(codes, f);
  const BlockDci blocks = block_dci(latent.importance, group, group);
  EXPECT_GT(blocks.disentanglement, 0.99);
  EXPECT_GT(blocks.completeness, 0.99);
  EXPECT_LT(latent.disentanglement, blocks.disentanglement - 0.1);
  // One region's codes leak half their weight into another region's factor: the block scores drop.
  codes.col(0) += codes.col(2);
  const BlockDci leaky = block_dci(dci(codes, f).importance, group, group);
  EXPECT_LT(leaky.disentanglement, 0.95);
}

}  // namespace
}  // namespace ledvae
