// Mesh readers and writers. Readers never merge, reorder or duplicate vertices (vertex order is the
// correspondence) and accept triangles only; errors are InputError naming the file and the item.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "analysis/geometry/mesh.h"

namespace ledvae {

// PLY: ascii, binary_little_endian, binary_big_endian; any scalar type for x/y/z and indices;
// optional red/green/blue[/alpha] colours (alpha defaults to 255).
Mesh read_ply(const std::filesystem::path& path);
Mesh parse_ply(const std::string& bytes, const std::string& name_for_errors);
// OBJ: `v` and `f` lines (v, v/t, v//n, v/t/n and negative indices); everything else is ignored.
Mesh read_obj(const std::filesystem::path& path);
// VTK legacy (.vtk) and XML PolyData (.vtp) through VTK's readers.
Mesh read_vtk(const std::filesystem::path& path);
// STL, binary or ascii (the size decides): corners with bit-identical coordinates are welded into one
// vertex, in the order first met; facets that weld to fewer than three vertices are dropped.
Mesh read_stl(const std::filesystem::path& path);
Mesh parse_stl(const std::string& bytes, const std::string& name_for_errors);
// Dispatch on the extension: ply, obj, vtk, vtp. STL is refused: it cannot carry correspondence.
Mesh read_mesh(const std::filesystem::path& path);
// A raw scan of its own topology (for `register`): ply, obj, stl, vtk, vtp; vertices that no face uses
// are dropped. InputError naming the file when it has no faces, fewer than `min_vertices`, or
// non-manifold edges (an edge of more than two faces) on more than 1 % of its edges.
Mesh read_scan(const std::filesystem::path& path, int min_vertices = 100);
// The same checks and clean-up on a scan already in memory (`file` names it in the errors); also refuses a
// face whose vertex index is out of range.
Mesh scan_surface(const Mesh& raw, const std::string& file, int min_vertices = 100);
bool is_scan_file(const std::filesystem::path& path);
bool is_mesh_file(const std::filesystem::path& path);

struct PlyWriteOptions {
  bool binary = true;            // binary_little_endian, else ascii
  bool colours = true;           // write the mesh's colours when it has them
  bool double_precision = false; // x/y/z as double instead of float
  // Extra per-vertex float properties (name, N values), e.g. a signed displacement field.
  std::vector<std::pair<std::string, Eigen::VectorXd>> scalars;
};
void write_ply(const std::filesystem::path& path, const Mesh& mesh, const PlyWriteOptions& options = {});
void write_obj(const std::filesystem::path& path, const Mesh& mesh);
void write_stl(const std::filesystem::path& path, const Mesh& mesh);  // binary, float coordinates

}  // namespace ledvae
