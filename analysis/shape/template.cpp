#include "analysis/shape/template.h"

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/io/mesh_io.h"
#include "analysis/geometry/normals.h"
#include "analysis/core/hash.h"

namespace ledvae {

Template make_template(Mesh mesh, const TemplateOptions& options, const std::string& name) {
  Template t;
  if (mesh.face_count() == 0) throw InputError(name + ": the template has no faces");
  if (!mesh.V.allFinite()) throw InputError(name + ": the template has non-finite coordinates");
  t.edges = unique_edges(mesh.F);
  t.adjacency = adjacency_from_edges(t.edges, mesh.vertex_count());
  t.normals = vertex_normals(mesh.V, mesh.F);
  if (!options.labels.empty()) {
    const auto labels = read_vertex_labels(options.labels, mesh.vertex_count());
    t.segmentation = regions_from_labels(labels, t.adjacency, options.include_contours);
  } else {
    if (!mesh.has_colours())
      throw InputError(name + ": the template has no vertex colours and no label file was given "
                       "(regions come from RGBA vertex colours or from --labels vertex,region CSV)");
    t.segmentation = regions_from_colours(mesh.C, t.adjacency, options.include_contours);
  }
  if (t.segmentation.regions.empty())
    throw InputError(name + ": no region has at least " + std::to_string(kMinimumFeatureVertices) +
                     " feature vertices");
  if (!options.palette.empty())
    apply_palette(t.segmentation, read_palette(options.palette), options.palette.string(), options.labels.empty());
  t.mesh = std::move(mesh);
  return t;
}

Template load_template(const std::filesystem::path& path, const TemplateOptions& options) {
  const std::string bytes = read_file_bytes(path);
  Mesh mesh = lower_extension(path) == "ply" ? parse_ply(bytes, path.string()) : read_mesh(path);
  Template t = make_template(std::move(mesh), options, path.string());
  t.file = path;
  t.sha256 = sha256_hex(bytes);
  return t;
}

}  // namespace ledvae
