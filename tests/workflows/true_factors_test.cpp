#include "workflows/true_factors.h"

#include <gtest/gtest.h>

#include <random>

#include "analysis/core/errors.h"
#include "analysis/io/npy.h"
#include "test_support.h"

namespace ledvae {
namespace {

// Meshes built exactly as mean + sum_j f_sj b_j (float32 in the cache): the fitted fields are the b_j, and
// only the train split's subjects (in split.csv order) are used.
TEST(TrueFactors, DisplacementFieldsOfAnExactLinearPopulationAreRecovered) {
  testing::ScratchDir dir;
  const int subjects = 40, vertices = 7, factors = 3;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd fields(3 * vertices, factors), mean(1, 3 * vertices), f(subjects, factors);
  for (Eigen::Index i = 0; i < fields.size(); ++i) fields.data()[i] = normal(rng);
  for (Eigen::Index i = 0; i < mean.size(); ++i) mean.data()[i] = 10 + normal(rng);
  for (Eigen::Index i = 0; i < f.size(); ++i) f.data()[i] = normal(rng);
  std::vector<float> cache;
  std::string split = "subject,split\n", table = "subject,a_1,a_2,size\n";
  for (int s = 0; s < subjects; ++s) {
    const Eigen::RowVectorXd x = mean + f.row(s) * fields.transpose();
    for (Eigen::Index c = 0; c < x.size(); ++c) cache.push_back(static_cast<float>(x[c]));
    const std::string name = "s" + std::to_string(s);
    split += name + "," + (s % 4 == 3 ? "test" : "train") + "\n";
    table += name + "," + std::to_string(f(s, 0)) + "," + std::to_string(f(s, 1)) + "," + std::to_string(f(s, 2)) + "\n";
  }
  write_npy(dir / "coordinates.npy", cache.data(), {subjects, vertices, 3});
  testing::write_text(dir / "split.csv", split);
  testing::write_text(dir / "factors.csv", table);
  const SplitSubjects train = ModelDirectory(dir.path()).split("train");
  ASSERT_EQ(train.names.size(), 30u);
  EXPECT_EQ(train.names[3], "s4");
  EXPECT_EQ(train.cache_rows[3], 4);
  const TrueFactors truth = read_true_factors(dir / "factors.csv", train.names);
  EXPECT_EQ(truth.names, (std::vector<std::string>{"a_1", "a_2", "size"}));
  const Eigen::MatrixXd fitted = factor_displacement_fields(dir.path(), train, truth);
  ASSERT_EQ(fitted.rows(), 3 * vertices);
  ASSERT_EQ(fitted.cols(), factors);
  // float32 coordinates near 10 and factors printed with 6 decimals limit the agreement to about 1e-4
  EXPECT_LT((fitted - fields).cwiseAbs().maxCoeff(), 2e-4);
  EXPECT_THROW(read_true_factors(dir / "factors.csv", {"s1", "nobody"}), InputError);
  SplitSubjects few = train;
  few.names.resize(4);
  few.cache_rows.resize(4);
  EXPECT_THROW(factor_displacement_fields(dir.path(), few, read_true_factors(dir / "factors.csv", few.names)), InputError);
}

}  // namespace
}  // namespace ledvae
