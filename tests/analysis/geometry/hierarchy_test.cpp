#include "analysis/geometry/hierarchy.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <set>

#include "analysis/synthetic/phantom.h"
#include "analysis/geometry/spirals.h"
#include "analysis/shape/template.h"
#include "test_support.h"

namespace ledvae {
namespace {

void expect_valid_level(const Mesh& fine, const HierarchyLevel& level) {
  ASSERT_EQ(static_cast<int>(level.kept.size()), level.mesh.vertex_count());
  EXPECT_TRUE(std::is_sorted(level.kept.begin(), level.kept.end()));
  for (size_t k = 0; k < level.kept.size(); ++k)  // D is a pure selection: positions are copied
    EXPECT_EQ(level.mesh.V.row(static_cast<Eigen::Index>(k)), fine.V.row(level.kept[k]));
  EXPECT_TRUE(is_manifold(level.mesh));
  ASSERT_EQ(level.up.rows(), fine.vertex_count());
  ASSERT_EQ(level.up.cols(), level.mesh.vertex_count());
  const Eigen::VectorXd sums = level.up * Eigen::VectorXd::Ones(level.up.cols());
  EXPECT_LT((sums.array() - 1.0).abs().maxCoeff(), 1e-6);
  Eigen::SparseMatrix<double, Eigen::RowMajor> rows = level.up;
  for (Eigen::Index r = 0; r < rows.rows(); ++r) EXPECT_LE(rows.row(r).nonZeros(), 3);
  for (size_t k = 0; k < level.kept.size(); ++k) {
    EXPECT_EQ(rows.coeff(level.kept[k], static_cast<Eigen::Index>(k)), 1.0);
    EXPECT_EQ(rows.row(level.kept[k]).nonZeros(), 1);
  }
}

TEST(Hierarchy, PhantomLevelsAreManifoldSelectionsWithBarycentricUpMatrices) {
  const Phantom p = make_phantom(5000);
  const Hierarchy h = build_hierarchy(p.mesh, {4, 4, 4});
  ASSERT_EQ(h.levels.size(), 3u);
  for (size_t l = 0; l < h.levels.size(); ++l) {
    expect_valid_level(h.meshes[l], h.levels[l]);
    EXPECT_GE(h.levels[l].mesh.vertex_count(), h.levels[l].target_vertices);
    EXPECT_LE(h.levels[l].mesh.vertex_count(), h.levels[l].target_vertices + 8);
  }
  EXPECT_EQ(h.levels[0].target_vertices, 1262);  // ceil(5048 / 4)
  const Hierarchy again = build_hierarchy(p.mesh, {4, 4, 4});
  for (size_t l = 0; l < h.levels.size(); ++l) {
    EXPECT_EQ(again.levels[l].kept, h.levels[l].kept);
    EXPECT_EQ(again.levels[l].mesh.F, h.levels[l].mesh.F);
    EXPECT_TRUE(again.levels[l].up.isApprox(h.levels[l].up, 0.0));
  }
}

std::vector<int> level_counts(const std::filesystem::path& file, const std::vector<int>& factors) {
  const Mesh m = load_template(file).mesh;
  const Hierarchy h = build_hierarchy(m, factors);
  std::vector<int> counts;
  for (size_t l = 0; l < h.levels.size(); ++l) {
    counts.push_back(h.levels[l].mesh.vertex_count());
    expect_valid_level(h.meshes[l], h.levels[l]);
  }
  return counts;
}

// Expected counts: ceil(N / factor) per level; the link condition never forced more.
TEST(Hierarchy, SharedTemplatesReachTheirTargetCounts) {
  LEDVAE_REQUIRE_SHARED_TEMPLATE(flame, "head_flame5023.ply");
  LEDVAE_REQUIRE_SHARED_TEMPLATE(uhm, "head_uhm71926.ply");
  LEDVAE_REQUIRE_SHARED_TEMPLATE(star, "body_star6890.ply");
  EXPECT_EQ(level_counts(flame, {4, 4, 4, 4}), (std::vector<int>{1256, 314, 79, 20}));
  EXPECT_EQ(level_counts(flame, {4, 2, 2, 2}), (std::vector<int>{1256, 628, 314, 157}));
  EXPECT_EQ(level_counts(star, {4, 4, 4}), (std::vector<int>{1723, 431, 108}));
  EXPECT_EQ(level_counts(uhm, {4, 4, 4, 4}), (std::vector<int>{17982, 4496, 1124, 281}));
}

// A hexagonal patch: centre 0, ring 1..6 counter-clockwise (z up), outer vertices 7..12 beyond
// each ring edge. Faces wind counter-clockwise seen from +z.
Mesh hex_patch() {
  Mesh m;
  m.V.resize(13, 3);
  m.V.row(0) << 0, 0, 0;
  for (int k = 0; k < 6; ++k) {
    const double a = M_PI / 3 * k, b = M_PI / 3 * (k + 0.5);
    m.V.row(1 + k) << std::cos(a), std::sin(a), 0;
    m.V.row(7 + k) << 1.8 * std::cos(b), 1.8 * std::sin(b), 0;
  }
  m.F.resize(12, 3);
  for (int k = 0; k < 6; ++k) {
    const int a = 1 + k, b = 1 + (k + 1) % 6, outer = 7 + k;
    m.F.row(k) << 0, a, b;
    m.F.row(6 + k) << a, outer, b;
  }
  return m;
}

TEST(Spirals, HandComputedSpiralsOnAHexagonalPatch) {
  const Mesh m = hex_patch();
  const auto rings = ordered_one_rings(m);
  // Interior vertex 0: smallest neighbour first, then in winding order.
  EXPECT_EQ(rings[0], (std::vector<int>{1, 2, 3, 4, 5, 6}));
  // Boundary vertex 1, faces (0,1,2): 2 -> 0; (0,6,1): 0 -> 6; (1,7,2): 7 -> 2; (6,12,1): 6 -> 12.
  // 7 has no predecessor, so the fan is 7, 2, 0, 6, 12.
  EXPECT_EQ(rings[1], (std::vector<int>{7, 2, 0, 6, 12}));
  const Spirals s = compute_spirals(m, 9, 1);
  auto row = [&](const Spirals& sp, int v) { return std::vector<int>(sp.row(v).data(), sp.row(v).data() + sp.cols()); };
  // Vertex 0: its ring, then next_ring: vertex 1's ring after its first ring-1 neighbour (2) gives
  // 12 (0 and 6 are not new), then before it 7; so 12, 7, 8, ...
  EXPECT_EQ(row(s, 0), (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 12, 7}));
  // Vertex 1: ring 7, 2, 0, 6, 12; next ring from 2's ring (8, 3, 0, 1, 7): after 0 nothing new,
  // before it 8, 3; from 0's ring after 2: 3 (taken), 4, 5; ...
  EXPECT_EQ(row(s, 1), (std::vector<int>{1, 7, 2, 0, 6, 12, 8, 3, 4}));
  // Length 4, dilation 2: every second of the first 8.
  EXPECT_EQ(row(compute_spirals(m, 4, 2), 0), (std::vector<int>{0, 2, 4, 6}));
}

TEST(Spirals, EveryRowHasLEntriesStartingWithItsVertex) {
  const Phantom p = make_phantom(2000);
  const Spirals s = compute_spirals(p.mesh, 9, 1);
  ASSERT_EQ(s.cols(), 9);
  for (Eigen::Index v = 0; v < s.rows(); ++v) {
    EXPECT_EQ(s(v, 0), v);
    std::set<int> unique(s.row(v).data(), s.row(v).data() + 9);
    EXPECT_EQ(unique.size(), 9u) << v;
  }
}

}  // namespace
}  // namespace ledvae
