#include "analysis/geometry/nicp.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "analysis/core/errors.h"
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

TEST(Nicp, ALandmarkPullsItsVertexAlongTheSurfaceWhichClosestPointsAloneNeverDo) {
  // The scan is the start surface itself, so every closest point holds its vertex in place; only the
  // landmark term can move a vertex, and it moves it along the surface onto another vertex's position.
  const Mesh head = make_phantom(2000).mesh;
  const SurfaceIndex surface(head.V, head.F);
  Eigen::Index tip;
  head.V.col(2).maxCoeff(&tip);
  Eigen::Index target = 0;
  double best = 1e9;
  for (Eigen::Index i = 0; i < head.V.rows(); ++i) {  // the vertex nearest 0.12 units from the tip
    const double off = std::abs((head.V.row(i) - head.V.row(tip)).norm() - 0.12);
    if (off < best) best = off, target = i;
  }
  NicpOptions o;
  const NicpResult still = nicp(Mesh{head.V, head.F, {}}, surface, o);
  EXPECT_LT((still.V.row(tip) - head.V.row(tip)).norm(), 1e-3);
  o.landmark_vertices = {static_cast<int>(tip)};
  o.landmark_targets = head.V.row(target);
  const NicpResult pulled = nicp(Mesh{head.V, head.F, {}}, surface, o);
  const double moved_off = (pulled.V.row(tip) - head.V.row(target)).norm();
  EXPECT_LT(moved_off, 0.25 * 0.12) << "the landmark vertex ends " << moved_off << " from its target";
  // The surface term keeps the mesh on the surface (the surface does not resist a slide along itself,
  // so the whole smooth head follows the landmark some way: the landmark term is what fixes the slide).
  std::vector<double> distances(pulled.distance.data(), pulled.distance.data() + pulled.distance.size());
  std::sort(distances.begin(), distances.end());
  EXPECT_LT(distances[distances.size() / 2], 1e-3);
  EXPECT_THROW(
      {
        o.landmark_targets.resize(0, 3);
        nicp(Mesh{head.V, head.F, {}}, surface, o);
      },
      UsageError);
}

}  // namespace
}  // namespace ledvae
