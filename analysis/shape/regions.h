// Template segmentation (as the LED reference code): a vertex is `contour` when a one-ring neighbour
// has another key (RGBA colour or label), else `feature`; regions in first-appearance order of their key
// in vertex order; keys with fewer than 3 feature vertices dropped. Index lists are ascending global indices.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "analysis/geometry/graph.h"
#include "analysis/geometry/mesh.h"

namespace ledvae {

using Rgba = std::array<std::uint8_t, 4>;

struct Region {
  std::string name;
  Rgba colour{0, 0, 0, 255};
  std::vector<int> feature;  // the region's vertices used by the method (contours appended if asked)
  std::vector<int> contour;  // border vertices of this key
};

struct DroppedKey {
  std::string key;  // "r,g,b,a" or the label
  int feature_count = 0;
  int contour_count = 0;
};

struct Segmentation {
  std::vector<Region> regions;
  std::vector<DroppedKey> dropped;  // keys with fewer than 3 feature vertices, in appearance order
  bool contours_included = false;
};

constexpr int kMinimumFeatureVertices = 3;

// From per-vertex RGBA colours. Names are region_00, region_01, ... until a palette is applied.
Segmentation regions_from_colours(const Colours& colours, const Adjacency& adjacency, bool include_contours);

// From per-vertex labels (empty label = no region). Regions are named by their label.
Segmentation regions_from_labels(const std::vector<std::string>& labels, const Adjacency& adjacency,
                                 bool include_contours);

// Label file: CSV with columns `vertex,region` (0-based vertex index); unlisted vertices have no region.
std::vector<std::string> read_vertex_labels(const std::filesystem::path& path, int vertex_count);

struct PaletteEntry {
  std::string name;
  std::array<std::uint8_t, 3> rgb;
};
// Palette CSV: `name,red,green,blue` (0-255).
std::vector<PaletteEntry> read_palette(const std::filesystem::path& path);

// Names colour-keyed regions from the palette (matched on RGB). A palette colour that no region of
// the template has is an InputError naming the palette file, the entry and its colour. For
// label-keyed regions the palette supplies display colours by name.
void apply_palette(Segmentation& segmentation, const std::vector<PaletteEntry>& palette,
                   const std::string& palette_file, bool colour_keyed);

// The mean of a per-vertex field (N values) over each region's vertices (members: index lists); 0 for
// an empty list.
Eigen::RowVectorXd region_means(const Eigen::VectorXd& field, const std::vector<std::vector<int>>& members);

// The region owning each of `vertex_count` vertices: the first whose index list holds it; -1 for none.
// InputError for an index outside 0..vertex_count-1.
std::vector<int> owning_regions(const std::vector<std::vector<int>>& members, int vertex_count);

}  // namespace ledvae
