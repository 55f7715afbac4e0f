#include "analysis/geometry/graph.h"

#include <gtest/gtest.h>

namespace ledvae {
namespace {

// A path graph 0 - 1 - ... - 9 as a strip of triangles' edges: region {3..9} has 3 one hop from the
// outside vertex 2, 4 two hops, 5 three; with fade_hops 3 the weights are smoothstep(h / 3).
TEST(BorderFade, SmoothstepOfTheHopsToTheNearestOutsideVertex) {
  Edges edges(9, 2);
  for (int i = 0; i < 9; ++i) edges.row(i) << i, i + 1;
  const Adjacency a = adjacency_from_edges(edges, 10);
  const std::vector<int> region{3, 4, 5, 6, 7, 8, 9};
  const Eigen::VectorXd w = border_fade(region, a, 3);
  auto smoothstep = [](double x) { return x * x * (3 - 2 * x); };
  EXPECT_DOUBLE_EQ(w[0], smoothstep(1.0 / 3));
  EXPECT_DOUBLE_EQ(w[1], smoothstep(2.0 / 3));
  for (int i = 2; i < 7; ++i) EXPECT_DOUBLE_EQ(w[i], 1.0);
  const std::vector<char> inside{0, 0, 0, 1, 1, 1, 1, 1, 1, 1};
  const std::vector<int> hops = hops_to_outside(inside, a);
  EXPECT_EQ(hops[2], 0);
  EXPECT_EQ(hops[9], 7);
  // A region that is the whole component has no border: weight 1 everywhere.
  const Eigen::VectorXd all = border_fade({0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, a, 3);
  EXPECT_EQ(all, Eigen::VectorXd::Ones(10));
}

}  // namespace
}  // namespace ledvae
