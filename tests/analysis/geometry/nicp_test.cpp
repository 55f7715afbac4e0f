#include "analysis/geometry/nicp.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "analysis/synthetic/phantom.h"

namespace ledvae {
namespace {

// A smooth bulge of the phantom: every vertex moves along +z by a Gaussian of its distance to the
// nose tip (0.1 at the tip, a phantom head is about 2.2 units tall).
Vertices bulged(const Vertices& V, double height) {
  Eigen::Index tip;
  V.col(2).maxCoeff(&tip);
  Vertices out = V;
  for (Eigen::Index i = 0; i < V.rows(); ++i) out(i, 2) += height * std::exp(-(V.row(i) - V.row(tip)).squaredNorm() / 2.0);
  return out;
}

TEST(Nicp, FitsASmoothDeformationOfTheSameSurfaceWithinItsNoiseFreeTolerance) {
  const Mesh head = make_phantom(2000).mesh;
  const Mesh target{bulged(head.V, 0.1), head.F, {}};
  const SurfaceIndex surface(target.V, target.F);
  NicpOptions o;
  o.min_cutoff = 0.2;  // the bulge's height: every true match is within it
  const NicpResult r = nicp(Mesh{head.V, head.F, {}}, surface, o);
  const double before = (head.V - target.V).rowwise().norm().mean();
  const double after = r.distance.mean();
  EXPECT_LT(after, 0.02 * before);
  // A smooth bulge along z slides little: the vertices land near their true positions too.
  EXPECT_LT((r.V - target.V).rowwise().norm().mean(), 0.25 * before);
  EXPECT_GT(std::count(r.supported.begin(), r.supported.end(), true), 0.95 * head.V.rows());
}

TEST(Nicp, WhereTheScanHasAHoleTheStartPositionIsKeptAndFlagged) {
  const Mesh head = make_phantom(2000).mesh;
  // The target is the head itself without the faces near the nose tip.
  Eigen::Index tip;
  head.V.col(2).maxCoeff(&tip);
  std::vector<Eigen::Index> kept;
  for (Eigen::Index f = 0; f < head.F.rows(); ++f)
    if ((head.V.row(head.F(f, 0)) - head.V.row(tip)).norm() > 0.25) kept.push_back(f);
  Faces F(static_cast<Eigen::Index>(kept.size()), 3);
  for (size_t k = 0; k < kept.size(); ++k) F.row(static_cast<Eigen::Index>(k)) = head.F.row(kept[k]);
  const SurfaceIndex surface(head.V, F);
  const NicpResult r = nicp(Mesh{head.V, head.F, {}}, surface, NicpOptions());
  EXPECT_FALSE(r.supported[static_cast<size_t>(tip)]);
  // Nothing pulls the unsupported nose: it stays where it started (the prior's position).
  EXPECT_LT((r.V - head.V).rowwise().norm().maxCoeff(), 1e-3);
}

}  // namespace
}  // namespace ledvae
