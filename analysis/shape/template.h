// The segmented template: its mesh (vertex order = correspondence) with cached derived quantities —
// unique edges, one-ring adjacency, vertex normals (normals.h), segmentation (regions.h), file checksum.
#pragma once
#include <filesystem>
#include <string>

#include "analysis/geometry/graph.h"
#include "analysis/geometry/mesh.h"
#include "analysis/shape/regions.h"

namespace ledvae {

struct TemplateOptions {
  std::filesystem::path palette;   // optional: names (and colours) of the regions
  std::filesystem::path labels;    // optional: per-vertex region labels instead of colours
  bool include_contours = false;   // append contour vertices to each region's vertex list
};

struct Template {
  Mesh mesh;
  Edges edges;
  Adjacency adjacency;
  Vertices normals;
  Segmentation segmentation;
  std::filesystem::path file;
  std::string sha256;  // of the template file's bytes

  int vertex_count() const { return mesh.vertex_count(); }
  int region_count() const { return static_cast<int>(segmentation.regions.size()); }
  const std::vector<Region>& regions() const { return segmentation.regions; }
};

// Builds the cached quantities for a mesh and a segmentation source.
Template make_template(Mesh mesh, const TemplateOptions& options, const std::string& name_for_errors);
// Loads a template file (any format read_mesh reads); it must have faces, and colours unless labels
// are given. InputError names the file and the problem.
Template load_template(const std::filesystem::path& path, const TemplateOptions& options = {});

}  // namespace ledvae
