#include "analysis/shape/regions.h"

#include <gtest/gtest.h>

#include "analysis/core/errors.h"

namespace ledvae {
namespace {

TEST(RegionMeans, AverageTheFieldOverEachList) {
  const Eigen::VectorXd field = (Eigen::VectorXd(5) << 1, 2, 3, 4, 10).finished();
  const Eigen::RowVectorXd m = region_means(field, {{0, 1}, {2, 3, 4}, {}});
  EXPECT_DOUBLE_EQ(m[0], 1.5);
  EXPECT_DOUBLE_EQ(m[1], 17.0 / 3.0);
  EXPECT_EQ(m[2], 0.0);
}

TEST(OwningRegions, TheFirstListHoldingAVertexOwnsIt) {
  // Vertex 2 is in both lists (a shared contour): the first region owns it; vertex 4 is in none.
  const std::vector<int> owner = owning_regions({{0, 1, 2}, {2, 3}}, 5);
  EXPECT_EQ(owner, (std::vector<int>{0, 0, 0, 1, -1}));
}

TEST(OwningRegions, AnIndexOutsideTheMeshIsRefused) {
  try {
    owning_regions({{0, 1}, {7}}, 5);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("vertex 7"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ledvae
