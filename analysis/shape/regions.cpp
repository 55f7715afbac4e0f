#include "analysis/shape/regions.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <unordered_map>

#include "analysis/io/csv.h"
#include "analysis/core/errors.h"

namespace ledvae {
namespace {

std::string default_name(size_t index) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "region_%02zu", index);
  return buffer;
}

// key_of_vertex: dense key ids numbered in first-appearance order, -1 = no region.
Segmentation segment(const std::vector<int>& key_of_vertex, int key_count, const Adjacency& adjacency,
                     bool include_contours, const std::vector<std::string>& key_names) {
  std::vector<Region> by_key(static_cast<size_t>(key_count));
  const int n = static_cast<int>(key_of_vertex.size());
  for (int v = 0; v < n; ++v) {
    const int key = key_of_vertex[v];
    if (key < 0) continue;
    bool contour = false;
    for (const int* u = adjacency.begin(v); u != adjacency.end(v); ++u)
      if (key_of_vertex[*u] != key) { contour = true; break; }
    (contour ? by_key[key].contour : by_key[key].feature).push_back(v);
  }
  Segmentation out;
  out.contours_included = include_contours;
  for (int k = 0; k < key_count; ++k) {
    Region& r = by_key[k];
    if (static_cast<int>(r.feature.size()) < kMinimumFeatureVertices) {
      out.dropped.push_back({key_names[k], static_cast<int>(r.feature.size()), static_cast<int>(r.contour.size())});
      continue;
    }
    if (include_contours) {
      r.feature.insert(r.feature.end(), r.contour.begin(), r.contour.end());
      std::sort(r.feature.begin(), r.feature.end());
    }
    out.regions.push_back(std::move(r));
  }
  return out;
}

}  // namespace

Segmentation regions_from_colours(const Colours& colours, const Adjacency& adjacency, bool include_contours) {
  const int n = adjacency.vertex_count();
  if (colours.rows() != n)
    throw InputError("the template has no per-vertex colours; give a label file (--labels) to define regions");
  std::unordered_map<std::uint32_t, int> key_ids;
  std::vector<Rgba> key_colours;
  std::vector<std::string> key_names;
  std::vector<int> key_of_vertex(static_cast<size_t>(n));
  for (int v = 0; v < n; ++v) {
    const Rgba c{colours(v, 0), colours(v, 1), colours(v, 2), colours(v, 3)};
    const std::uint32_t packed = (std::uint32_t(c[0]) << 24) | (std::uint32_t(c[1]) << 16) |
                                 (std::uint32_t(c[2]) << 8) | std::uint32_t(c[3]);
    auto [it, inserted] = key_ids.emplace(packed, static_cast<int>(key_colours.size()));
    if (inserted) {
      key_colours.push_back(c);
      key_names.push_back(std::to_string(c[0]) + "," + std::to_string(c[1]) + "," + std::to_string(c[2]) + "," +
                          std::to_string(c[3]));
    }
    key_of_vertex[v] = it->second;
  }
  Segmentation s = segment(key_of_vertex, static_cast<int>(key_colours.size()), adjacency, include_contours, key_names);
  for (size_t r = 0; r < s.regions.size(); ++r) {
    const int v = s.regions[r].feature.front();
    s.regions[r].colour = key_colours[key_of_vertex[v]];
    s.regions[r].name = default_name(r);
  }
  return s;
}

Segmentation regions_from_labels(const std::vector<std::string>& labels, const Adjacency& adjacency,
                                 bool include_contours) {
  const int n = adjacency.vertex_count();
  if (static_cast<int>(labels.size()) != n)
    throw std::invalid_argument("regions_from_labels: label count differs from the vertex count");
  std::map<std::string, int> key_ids;
  std::vector<std::string> key_names;
  std::vector<int> key_of_vertex(static_cast<size_t>(n), -1);
  for (int v = 0; v < n; ++v) {
    if (labels[v].empty()) continue;
    auto [it, inserted] = key_ids.emplace(labels[v], static_cast<int>(key_names.size()));
    if (inserted) key_names.push_back(labels[v]);
    key_of_vertex[v] = it->second;
  }
  Segmentation s = segment(key_of_vertex, static_cast<int>(key_names.size()), adjacency, include_contours, key_names);
  for (size_t r = 0; r < s.regions.size(); ++r) {
    const int v = s.regions[r].feature.front();
    s.regions[r].name = key_names[key_of_vertex[v]];
    // A deterministic distinct display colour until a palette supplies one (golden-angle hues).
    const double h = std::fmod(0.618033988749895 * static_cast<double>(r), 1.0) * 6.0;
    const double x = 1.0 - std::fabs(std::fmod(h, 2.0) - 1.0);
    double rgb[3] = {0, 0, 0};
    const int sector = static_cast<int>(h);
    const double table[6][3] = {{1, x, 0}, {x, 1, 0}, {0, 1, x}, {0, x, 1}, {x, 0, 1}, {1, 0, x}};
    for (int c = 0; c < 3; ++c) rgb[c] = 40 + 200 * table[sector % 6][c];
    s.regions[r].colour = {static_cast<std::uint8_t>(rgb[0]), static_cast<std::uint8_t>(rgb[1]),
                           static_cast<std::uint8_t>(rgb[2]), 255};
  }
  return s;
}

std::vector<std::string> read_vertex_labels(const std::filesystem::path& path, int vertex_count) {
  const CsvTable table = read_csv(path);
  const int vertex_column = table.column("vertex");
  const int region_column = table.column("region");
  std::vector<std::string> labels(static_cast<size_t>(vertex_count));
  std::vector<char> seen(static_cast<size_t>(vertex_count), 0);
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const double value = table.number(r, vertex_column);
    const std::string where = path.string() + ": line " + std::to_string(table.line_numbers[r]);
    if (value != std::floor(value) || value < 0 || value >= vertex_count)
      throw InputError(where + ": vertex " + table.rows[r][vertex_column] + " is not an index in [0, " +
                       std::to_string(vertex_count) + ")");
    const int v = static_cast<int>(value);
    if (seen[v]) throw InputError(where + ": vertex " + std::to_string(v) + " is listed twice");
    seen[v] = 1;
    labels[v] = table.rows[r][region_column];
  }
  return labels;
}

std::vector<PaletteEntry> read_palette(const std::filesystem::path& path) {
  const CsvTable table = read_csv(path);
  const int name = table.column("name");
  const int channels[3] = {table.column("red"), table.column("green"), table.column("blue")};
  std::vector<PaletteEntry> palette;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    PaletteEntry e;
    e.name = table.rows[r][name];
    if (e.name.empty())
      throw InputError(path.string() + ": line " + std::to_string(table.line_numbers[r]) + ": empty region name");
    for (int c = 0; c < 3; ++c) {
      const double v = table.number(r, channels[c]);
      if (v < 0 || v > 255 || v != std::floor(v))
        throw InputError(path.string() + ": line " + std::to_string(table.line_numbers[r]) + ": colour value " +
                         table.rows[r][channels[c]] + " is not an integer in [0, 255]");
      e.rgb[c] = static_cast<std::uint8_t>(v);
    }
    for (const auto& other : palette)
      if (other.name == e.name)
        throw InputError(path.string() + ": line " + std::to_string(table.line_numbers[r]) + ": region name '" +
                         e.name + "' appears twice");
    palette.push_back(e);
  }
  if (palette.empty()) throw InputError(path.string() + ": palette has no entries");
  return palette;
}

void apply_palette(Segmentation& s, const std::vector<PaletteEntry>& palette, const std::string& file,
                   bool colour_keyed) {
  for (const PaletteEntry& e : palette) {
    const std::string colour = std::to_string(e.rgb[0]) + "," + std::to_string(e.rgb[1]) + "," + std::to_string(e.rgb[2]);
    bool matched = false;
    for (Region& r : s.regions) {
      const bool match = colour_keyed ? (r.colour[0] == e.rgb[0] && r.colour[1] == e.rgb[1] && r.colour[2] == e.rgb[2])
                                      : r.name == e.name;
      if (!match) continue;
      if (colour_keyed) r.name = e.name;
      else r.colour = {e.rgb[0], e.rgb[1], e.rgb[2], 255};
      matched = true;
    }
    if (matched) continue;
    if (colour_keyed) {
      for (const DroppedKey& d : s.dropped)
        if (d.key.rfind(colour + ",", 0) == 0)
          throw InputError(file + ": palette entry '" + e.name + "' (" + colour + ") is a template colour with only " +
                           std::to_string(d.feature_count) + " feature vertices, fewer than the " +
                           std::to_string(kMinimumFeatureVertices) + " a region needs");
      throw InputError(file + ": palette entry '" + e.name + "' has colour " + colour +
                       ", which no vertex of the template has");
    }
    throw InputError(file + ": palette entry '" + e.name + "' names no region of the label file");
  }
  for (size_t a = 0; a < s.regions.size(); ++a)
    for (size_t b = a + 1; b < s.regions.size(); ++b)
      if (s.regions[a].name == s.regions[b].name)
        throw InputError(file + ": two template colours are both named '" + s.regions[a].name + "'");
}

Eigen::RowVectorXd region_means(const Eigen::VectorXd& field, const std::vector<std::vector<int>>& members) {
  Eigen::RowVectorXd means(static_cast<Eigen::Index>(members.size()));
  for (size_t r = 0; r < members.size(); ++r) {
    double sum = 0;
    for (int v : members[r]) sum += field[v];
    means[static_cast<Eigen::Index>(r)] = members[r].empty() ? 0.0 : sum / static_cast<double>(members[r].size());
  }
  return means;
}

std::vector<int> owning_regions(const std::vector<std::vector<int>>& members, int vertex_count) {
  std::vector<int> owner(static_cast<size_t>(std::max(vertex_count, 0)), -1);
  for (size_t r = 0; r < members.size(); ++r)
    for (int v : members[r]) {
      if (v < 0 || v >= vertex_count)
        throw InputError("region " + std::to_string(r) + " lists vertex " + std::to_string(v) + " of a mesh with " +
                         std::to_string(vertex_count) + " vertices");
      if (owner[static_cast<size_t>(v)] < 0) owner[static_cast<size_t>(v)] = static_cast<int>(r);
    }
  return owner;
}

}  // namespace ledvae
