#include "analysis/geometry/region_spirals.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "analysis/geometry/graph.h"
#include "analysis/shape/regions.h"
#include "analysis/synthetic/phantom.h"

namespace ledvae {
namespace {

struct PhantomLayout {
  Hierarchy hierarchy;
  std::vector<Spirals> spirals;
  std::vector<std::vector<int>> regions;
};

// The phantom's 12 regions with their contours; region 0 also takes ten vertices of region 1, so that two
// copies share template vertices (the layout allows overlapping regions).
PhantomLayout phantom_layout() {
  const Phantom p = make_phantom(2000);
  PhantomLayout out;
  out.hierarchy = build_hierarchy(p.mesh, {4, 4, 4});
  for (size_t l = 0; l < out.hierarchy.levels.size(); ++l) out.spirals.push_back(compute_spirals(out.hierarchy.meshes[l]));
  const Segmentation s = regions_from_colours(p.mesh.C, adjacency_from_edges(unique_edges(p.mesh.F), p.mesh.vertex_count()), true);
  for (const Region& r : s.regions) out.regions.push_back(r.feature);
  out.regions[0].insert(out.regions[0].end(), out.regions[1].begin(), out.regions[1].begin() + 10);
  return out;
}

// The region copy (index into offsets) that holds union entry e.
int copy_of(const std::vector<int>& offsets, int e) {
  for (size_t w = 0; w + 1 < offsets.size(); ++w)
    if (e >= offsets[w] && e < offsets[w + 1]) return static_cast<int>(w);
  return -1;
}

TEST(RegionSpirals, EveryEntryOfACopyReachesOnlyItsOwnRegionsVertices) {
  const PhantomLayout p = phantom_layout();
  ASSERT_EQ(p.regions.size(), 12u);
  const RegionSpiralLayout layout = region_spiral_layout(p.hierarchy, p.spirals, p.regions, 8);
  ASSERT_EQ(layout.levels.size(), 3u);
  ASSERT_EQ(layout.stage_offsets.size(), 4u);
  // Level 0: the copies are the regions' vertex sets, end to end; the shared vertices make the union larger than the mesh.
  size_t total = 0;
  for (size_t w = 0; w < p.regions.size(); ++w) {
    const std::vector<int>& o = layout.levels[0].offsets;
    const std::set<int> copy(layout.gather.begin() + o[w], layout.gather.begin() + o[w + 1]);
    EXPECT_EQ(copy, std::set<int>(p.regions[w].begin(), p.regions[w].end())) << "region " << w;
    total += p.regions[w].size();
  }
  EXPECT_EQ(layout.gather.size(), total);
  EXPECT_EQ(static_cast<int>(total), p.hierarchy.meshes[0].vertex_count() + 10);
  // origin[l][e]: the template vertex of union entry e of level l, followed down through the pools.
  std::vector<std::vector<int>> origin{layout.gather};
  for (size_t l = 0; l < layout.levels.size(); ++l) {
    const RegionSpiralLevel& level = layout.levels[l];
    ASSERT_EQ(level.spirals.rows(), level.offsets.back());
    ASSERT_EQ(level.spirals.cols(), p.spirals[l].cols());
    int truncated = 0;
    for (Eigen::Index e = 0; e < level.spirals.rows(); ++e) {
      const int w = copy_of(level.offsets, static_cast<int>(e));
      EXPECT_EQ(level.spirals(e, 0), e);  // a spiral starts at its centre
      for (Eigen::Index j = 0; j < level.spirals.cols(); ++j) {
        EXPECT_EQ(copy_of(level.offsets, level.spirals(e, j)), w) << "level " << l << " entry " << e;
        truncated += j > 0 && level.spirals(e, j) == e;
      }
    }
    EXPECT_GT(truncated, 0);  // the copies' borders cut spirals
    std::vector<int> next;
    for (size_t k = 0; k < level.kept.size(); ++k) {
      next.push_back(origin[l][static_cast<size_t>(level.kept[k])]);
      EXPECT_EQ(copy_of(level.offsets, level.kept[k]), copy_of(layout.stage_offsets[l + 1], static_cast<int>(k)));
    }
    origin.push_back(next);
  }
  // Every entry of every stage is a vertex of its own region, and the heads read enough of them.
  for (size_t s = 0; s < origin.size(); ++s)
    for (size_t e = 0; e < origin[s].size(); ++e) {
      const int w = copy_of(layout.stage_offsets[s], static_cast<int>(e));
      ASSERT_GE(w, 0);
      const std::vector<int>& r = p.regions[static_cast<size_t>(w)];
      EXPECT_TRUE(std::find(r.begin(), r.end(), origin[s][e]) != r.end());
    }
  for (size_t w = 0; w < p.regions.size(); ++w) {
    const int stage = layout.head_stage[w];
    if (stage > 0) EXPECT_GE(layout.head_vertices(static_cast<int>(w)), 8);
    if (stage + 1 < static_cast<int>(layout.stage_offsets.size())) {
      const std::vector<int>& deeper = layout.stage_offsets[static_cast<size_t>(stage) + 1];
      EXPECT_LT(deeper[w + 1] - deeper[w], 8) << "region " << w << " could read a deeper stage";
    }
  }
}

TEST(RegionSpirals, BadRegionsAreRefused) {
  const PhantomLayout p = phantom_layout();
  std::vector<std::vector<int>> regions = p.regions;
  regions[3].clear();
  EXPECT_THROW(region_spiral_layout(p.hierarchy, p.spirals, regions), std::invalid_argument);
  regions = p.regions;
  regions[0].push_back(p.hierarchy.meshes[0].vertex_count());
  EXPECT_THROW(region_spiral_layout(p.hierarchy, p.spirals, regions), std::invalid_argument);
  EXPECT_THROW(region_spiral_layout(p.hierarchy, {p.spirals[0]}, p.regions), std::invalid_argument);
}

}  // namespace
}  // namespace ledvae
