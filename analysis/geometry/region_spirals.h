// The index tables of the region-spiral encoder (encoder/network.h): every region's vertex set is its own
// copy ("the union": the regions' vertices laid end to end, region by region, ascending within each), at
// every level of the mesh hierarchy. A copy's spiral entries outside its region are replaced by the
// spiral's centre, and pooling keeps a copy's vertices that the hierarchy keeps, so a feature of region
// w's copy depends on region w's template vertices only, at every level, whatever the weights.
#pragma once
#include <vector>

#include "analysis/geometry/hierarchy.h"
#include "analysis/geometry/spirals.h"

namespace ledvae {

struct RegionSpiralLevel {
  Spirals spirals;               // (U_l x L): union indices of level l
  std::vector<int> kept;         // (U_{l+1}): the union index in level l of each union entry of level l + 1
  std::vector<int> offsets;      // (R + 1): region w's copy is entries offsets[w] .. offsets[w + 1] - 1
};

struct RegionSpiralLayout {
  std::vector<int> gather;                  // (U_0): the template vertex of each union entry of level 0
  std::vector<RegionSpiralLevel> levels;    // one per hierarchy level (a spiral convolution, then a pool)
  // Stages of features: 0 is the first convolution's output (union level 0), s >= 1 the output of pool
  // s - 1 (union level s). stage_offsets[s] as RegionSpiralLevel::offsets.
  std::vector<std::vector<int>> stage_offsets;
  // Per region, the stage its code head reads: the deepest with at least `min_head_vertices` of the
  // region's vertices (0 when even stage 1 has fewer).
  std::vector<int> head_stage;
  int head_vertices(int region) const {
    const std::vector<int>& o = stage_offsets[static_cast<size_t>(head_stage[static_cast<size_t>(region)])];
    return o[static_cast<size_t>(region) + 1] - o[static_cast<size_t>(region)];
  }
};

// spirals[l] on hierarchy.meshes[l]; region_vertices: template vertex indices per region (they may
// overlap: contours). std::invalid_argument for an empty region or an index out of range.
RegionSpiralLayout region_spiral_layout(const Hierarchy& hierarchy, const std::vector<Spirals>& spirals,
                                        const std::vector<std::vector<int>>& region_vertices, int min_head_vertices = 8);

}  // namespace ledvae
