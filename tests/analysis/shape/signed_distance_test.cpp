#include "analysis/shape/signed_distance.h"

#include <gtest/gtest.h>

#include "analysis/core/errors.h"

namespace ledvae {
namespace {

struct Pair {
  Vertices d = Vertices(3, 3), n = Vertices(3, 3);
  Pair() {
    n << 0, 0, 1, 1, 0, 0, 0, 1, 0;
    d << 3, 0, 4, -1, 2, 0, 1, 0, 0;  // 4 along and 3 across, 1 against and 2 across, only across
  }
};

TEST(SignedDistanceField, EachVariantIsItsFormula) {
  const Pair p;
  const Eigen::MatrixXd norm = displacement_field(p.d, p.n, SignedDistance::Norm);
  ASSERT_EQ(norm.cols(), 1);
  EXPECT_DOUBLE_EQ(norm(0, 0), 5.0);
  EXPECT_DOUBLE_EQ(norm(1, 0), -std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(norm(2, 0), 0.0);  // sign(0) = 0: a purely tangential displacement vanishes
  const Eigen::MatrixXd normal = displacement_field(p.d, p.n, SignedDistance::Normal);
  ASSERT_EQ(normal.cols(), 1);
  EXPECT_DOUBLE_EQ(normal(0, 0), 4.0);
  EXPECT_DOUBLE_EQ(normal(1, 0), -1.0);
  EXPECT_DOUBLE_EQ(normal(2, 0), 0.0);
  const Eigen::MatrixXd xyz = displacement_field(p.d, p.n, SignedDistance::Xyz);
  ASSERT_EQ(xyz.cols(), 3);
  EXPECT_EQ(Eigen::MatrixXd(p.d), xyz);
}

// normal and xyz are linear in d; norm is not (|d| of a sum is not the sum of |d|).
TEST(SignedDistanceField, NormalAndXyzAreLinearNormIsNot) {
  const Pair p;
  Vertices e(3, 3);
  e << 0, 1, -4, 2, 0, 0, 0, -1, 0;
  for (SignedDistance v : {SignedDistance::Normal, SignedDistance::Xyz}) {
    const Eigen::MatrixXd sum = displacement_field(p.d + 2 * e, p.n, v);
    EXPECT_LT((sum - displacement_field(p.d, p.n, v) - 2 * displacement_field(e, p.n, v)).cwiseAbs().maxCoeff(), 1e-12);
  }
  const Eigen::MatrixXd sum = displacement_field(p.d + 2 * e, p.n, SignedDistance::Norm);
  EXPECT_GT((sum - displacement_field(p.d, p.n, SignedDistance::Norm) - 2 * displacement_field(e, p.n, SignedDistance::Norm))
                .cwiseAbs()
                .maxCoeff(),
            1.0);
}

TEST(SignedDistanceField, NamesRoundTripAndUnknownNamesAreUsageErrors) {
  for (SignedDistance v : {SignedDistance::Norm, SignedDistance::Normal, SignedDistance::Xyz})
    EXPECT_EQ(parse_signed_distance(signed_distance_name(v)), v);
  EXPECT_EQ(channel_count(SignedDistance::Xyz), 3);
  EXPECT_EQ(channel_count(SignedDistance::Normal), 1);
  try {
    parse_signed_distance("tangent");
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--signed-distance 'tangent': expected norm, normal or xyz"), std::string::npos);
  }
}

}  // namespace
}  // namespace ledvae
