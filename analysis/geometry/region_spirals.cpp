#include "analysis/geometry/region_spirals.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace ledvae {

namespace {

// The union of one level: the level's vertex ids of each region's copy, region by region.
struct UnionLevel {
  std::vector<std::vector<int>> members;  // per region, ascending level ids

  std::vector<int> offsets() const {
    std::vector<int> o{0};
    for (const auto& m : members) o.push_back(o.back() + static_cast<int>(m.size()));
    return o;
  }
};

Spirals union_spirals(const UnionLevel& level, const Spirals& spirals) {
  const std::vector<int> offsets = level.offsets();
  Spirals out(offsets.back(), spirals.cols());
  std::vector<int> position(static_cast<size_t>(spirals.rows()), -1);
  for (size_t w = 0; w < level.members.size(); ++w) {
    const std::vector<int>& members = level.members[w];
    for (size_t i = 0; i < members.size(); ++i) position[static_cast<size_t>(members[i])] = offsets[w] + static_cast<int>(i);
    for (size_t i = 0; i < members.size(); ++i) {
      const Eigen::Index row = offsets[w] + static_cast<Eigen::Index>(i);
      for (Eigen::Index j = 0; j < spirals.cols(); ++j) {
        const int at = position[static_cast<size_t>(spirals(members[i], j))];
        out(row, j) = at >= 0 ? at : static_cast<int>(row);  // outside the region: the centre again
      }
    }
    for (int v : members) position[static_cast<size_t>(v)] = -1;
  }
  return out;
}

}  // namespace

RegionSpiralLayout region_spiral_layout(const Hierarchy& hierarchy, const std::vector<Spirals>& spirals,
                                        const std::vector<std::vector<int>>& region_vertices, int min_head_vertices) {
  const size_t levels = hierarchy.levels.size();
  if (spirals.size() != levels || hierarchy.meshes.size() < levels)
    throw std::invalid_argument("region spirals: " + std::to_string(spirals.size()) + " spiral tables for " +
                                std::to_string(levels) + " hierarchy levels");
  UnionLevel level;
  const int vertices = hierarchy.meshes.empty() ? 0 : hierarchy.meshes[0].vertex_count();
  for (size_t w = 0; w < region_vertices.size(); ++w) {
    std::vector<int> m = region_vertices[w];
    std::sort(m.begin(), m.end());
    m.erase(std::unique(m.begin(), m.end()), m.end());
    if (m.empty()) throw std::invalid_argument("region spirals: region " + std::to_string(w) + " has no vertices");
    if (m.front() < 0 || m.back() >= vertices)
      throw std::invalid_argument("region spirals: region " + std::to_string(w) + " names a vertex outside the template");
    level.members.push_back(std::move(m));
  }
  RegionSpiralLayout layout;
  for (const auto& m : level.members) layout.gather.insert(layout.gather.end(), m.begin(), m.end());
  for (size_t l = 0; l < levels; ++l) {
    if (spirals[l].rows() != hierarchy.meshes[l].vertex_count())
      throw std::invalid_argument("region spirals: level " + std::to_string(l) + "'s spirals do not match its mesh");
    RegionSpiralLevel out;
    out.offsets = level.offsets();
    out.spirals = union_spirals(level, spirals[l]);
    std::vector<int> coarse(static_cast<size_t>(hierarchy.meshes[l].vertex_count()), -1);
    const std::vector<int>& kept = hierarchy.levels[l].kept;
    for (size_t k = 0; k < kept.size(); ++k) coarse[static_cast<size_t>(kept[k])] = static_cast<int>(k);
    UnionLevel next;
    for (size_t w = 0; w < level.members.size(); ++w) {
      next.members.emplace_back();
      for (size_t i = 0; i < level.members[w].size(); ++i) {
        const int c = coarse[static_cast<size_t>(level.members[w][i])];
        if (c < 0) continue;
        next.members.back().push_back(c);  // kept is ascending, so the copy stays ascending
        out.kept.push_back(out.offsets[w] + static_cast<int>(i));
      }
    }
    layout.stage_offsets.push_back(out.offsets);
    layout.levels.push_back(std::move(out));
    level = std::move(next);
  }
  layout.stage_offsets.push_back(level.offsets());
  // stage_offsets[0] is level 0's union (the first convolution's output), stage s >= 1 level s's.
  for (size_t w = 0; w < region_vertices.size(); ++w) {
    int stage = 0;
    for (size_t s = 1; s < layout.stage_offsets.size(); ++s)
      if (layout.stage_offsets[s][w + 1] - layout.stage_offsets[s][w] >= min_head_vertices) stage = static_cast<int>(s);
    layout.head_stage.push_back(stage);
  }
  return layout;
}

}  // namespace ledvae
