#include "analysis/io/mesh_io.h"

#include <vtkCellArray.h>
#include <vtkDataArray.h>
#include <vtkIdList.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkPolyDataReader.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedCharArray.h>
#include <vtkXMLPolyDataReader.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <regex>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/io/vtk_legacy_check.h"

namespace ledvae {

namespace {

// The counts a VTK file declares (legacy "POINTS n", "POLYGONS n size"; XML NumberOfPoints and
// NumberOfPolys of every Piece), checked against the file's size before VTK allocates them: VTK
// allocates what the header says and a header claiming 10^12 points ended in std::bad_alloc. Every
// point and triangle takes at least 3 bytes uncompressed; zlib compresses at most about 1032:1.
void check_declared_vtk_counts(const std::filesystem::path& path, bool xml) {
  std::ifstream in(path, std::ios::binary);
  std::string head(1 << 16, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  const double size = static_cast<double>(std::filesystem::file_size(path));
  auto total = [&](const std::regex& pattern) {
    double sum = 0;
    for (auto it = std::sregex_iterator(head.begin(), head.end(), pattern); it != std::sregex_iterator(); ++it)
      sum += std::stod((*it)[1].str());
    return sum;
  };
  const double points = total(std::regex(xml ? R"re(NumberOfPoints\s*=\s*"(\d+)")re" : R"re(\bPOINTS\s+(\d+))re"));
  const double polys = total(std::regex(xml ? R"re(NumberOfPolys\s*=\s*"(\d+)")re" : R"re(\bPOLYGONS\s+(\d+))re"));
  const bool compressed = xml && head.find("compressor=") != std::string::npos;
  const double needed = 3.0 * (points + polys) / (compressed ? 1100.0 : 1.0);
  if (needed > size) {
    char message[256];
    std::snprintf(message, sizeof message,
                  ": the header declares %.0f points and %.0f polygons, which need at least %.3g bytes%s, but the file has %.0f",
                  points, polys, needed, compressed ? " even compressed" : "", size);
    throw InputError(path.string() + message);
  }
}

}  // namespace

Mesh read_vtk(const std::filesystem::path& path) {
  const std::string file = path.string();
  if (!std::filesystem::is_regular_file(path)) throw InputError(file + ": cannot open file for reading");
  check_declared_vtk_counts(path, lower_extension(path) == "vtp");
  vtkSmartPointer<vtkPolyData> poly;
  if (lower_extension(path) == "vtp") {
    auto reader = vtkSmartPointer<vtkXMLPolyDataReader>::New();
    reader->SetFileName(file.c_str());
    if (!reader->CanReadFile(file.c_str())) throw InputError(file + ": not a VTK XML PolyData file");
    reader->Update();
    if (reader->GetErrorCode() != 0) throw InputError(file + ": VTK could not read the file");
    poly = reader->GetOutput();
  } else {
    auto reader = vtkSmartPointer<vtkPolyDataReader>::New();
    reader->SetFileName(file.c_str());
    if (!reader->IsFilePolyData()) throw InputError(file + ": not a VTK legacy POLYDATA file");
    check_vtk_legacy_geometry(read_file_bytes(path), file);
    reader->Update();
    if (reader->GetErrorCode() != 0) throw InputError(file + ": VTK could not read the file");
    poly = reader->GetOutput();
  }
  if (!poly || poly->GetNumberOfPoints() == 0) throw InputError(file + ": no points in the file");
  if (poly->GetNumberOfStrips() > 0 || poly->GetNumberOfLines() > 0)
    throw InputError(file + ": contains strips or lines; only triangle meshes are supported");
  Mesh mesh;
  const vtkIdType n = poly->GetNumberOfPoints();
  mesh.V.resize(n, 3);
  for (vtkIdType i = 0; i < n; ++i) {
    double p[3];
    poly->GetPoint(i, p);
    mesh.V.row(i) << p[0], p[1], p[2];
  }
  vtkCellArray* polys = poly->GetPolys();
  mesh.F.resize(polys->GetNumberOfCells(), 3);
  auto ids = vtkSmartPointer<vtkIdList>::New();
  polys->InitTraversal();
  for (vtkIdType f = 0; polys->GetNextCell(ids); ++f) {
    if (ids->GetNumberOfIds() != 3)
      throw InputError(file + ": face " + std::to_string(f) + " has " + std::to_string(ids->GetNumberOfIds()) +
                       " vertices; only triangle meshes are supported");
    for (int c = 0; c < 3; ++c) {
      const vtkIdType id = ids->GetId(c);
      if (id < 0 || id >= n) throw InputError(file + ": face " + std::to_string(f) + " refers to point " + std::to_string(id) +
                                              ", not one of the " + std::to_string(n) + " points");
      mesh.F(f, c) = static_cast<int>(id);
    }
  }
  vtkDataArray* scalars = poly->GetPointData()->GetScalars();
  if (scalars && vtkUnsignedCharArray::SafeDownCast(scalars) &&
      (scalars->GetNumberOfComponents() == 3 || scalars->GetNumberOfComponents() == 4)) {
    mesh.C.resize(n, 4);
    const int k = scalars->GetNumberOfComponents();
    for (vtkIdType i = 0; i < n; ++i)
      for (int c = 0; c < 4; ++c)
        mesh.C(i, c) = c < k ? static_cast<std::uint8_t>(scalars->GetComponent(i, c)) : 255;
  }
  return mesh;
}

bool is_mesh_file(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  return ext == "ply" || ext == "obj" || ext == "vtk" || ext == "vtp";
}

Mesh read_mesh(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (ext == "ply") return read_ply(path);
  if (ext == "obj") return read_obj(path);
  if (ext == "vtk" || ext == "vtp") return read_vtk(path);
  if (ext == "stl")
    throw InputError(path.string() +
                     ": STL stores a separate copy of every vertex per triangle, so it cannot carry the "
                     "template's vertex correspondence; export the mesh as PLY or OBJ");
  throw InputError(path.string() + ": unknown mesh format '" + ext + "' (expected ply, obj, vtk or vtp)");
}

bool is_scan_file(const std::filesystem::path& path) { return is_mesh_file(path) || lower_extension(path) == "stl"; }

Mesh read_scan(const std::filesystem::path& path, int min_vertices) {
  return scan_surface(lower_extension(path) == "stl" ? read_stl(path) : read_mesh(path), path.string(), min_vertices);
}

Mesh scan_surface(const Mesh& raw, const std::string& file, int min_vertices) {
  for (Eigen::Index f = 0; f < raw.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (raw.F(f, k) < 0 || raw.F(f, k) >= raw.V.rows())
        throw InputError(file + ": face " + std::to_string(f) + " refers to vertex " + std::to_string(raw.F(f, k)) + ", not one of the " +
                         std::to_string(raw.V.rows()) + " points");
  if (raw.F.rows() == 0)
    throw InputError(file + ": no faces (" + std::to_string(raw.V.rows()) + " points); registration needs a surface mesh");
  std::vector<int> new_index(static_cast<size_t>(raw.V.rows()), -1);
  int kept = 0;
  for (Eigen::Index f = 0; f < raw.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (new_index[static_cast<size_t>(raw.F(f, k))] < 0) new_index[static_cast<size_t>(raw.F(f, k))] = kept++;
  if (kept < min_vertices)
    throw InputError(file + ": only " + std::to_string(kept) + " vertices in faces; a scan needs at least " +
                     std::to_string(min_vertices));
  Mesh scan;
  scan.V.resize(kept, 3);
  std::vector<int> file_index(static_cast<size_t>(kept));
  for (Eigen::Index i = 0; i < raw.V.rows(); ++i)
    if (new_index[static_cast<size_t>(i)] >= 0) {
      scan.V.row(new_index[static_cast<size_t>(i)]) = raw.V.row(i);
      file_index[static_cast<size_t>(new_index[static_cast<size_t>(i)])] = static_cast<int>(i);
    }
  scan.F.resize(raw.F.rows(), 3);
  for (Eigen::Index f = 0; f < raw.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) scan.F(f, k) = new_index[static_cast<size_t>(raw.F(f, k))];
  if (!scan.V.allFinite()) throw InputError(file + ": a non-finite coordinate");
  std::map<std::pair<int, int>, int> uses;
  for (Eigen::Index f = 0; f < scan.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = scan.F(f, k), b = scan.F(f, (k + 1) % 3);
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  size_t non_manifold = 0;
  std::pair<int, int> first{-1, -1};
  for (const auto& [edge, count] : uses)
    if (count > 2 && non_manifold++ == 0) first = edge;
  if (static_cast<double>(non_manifold) > 0.01 * static_cast<double>(uses.size()))
    throw InputError(file + ": " + std::to_string(non_manifold) + " of " + std::to_string(uses.size()) +
                     " edges are shared by more than two faces (first: the edge of vertices " +
                     std::to_string(file_index[static_cast<size_t>(first.first)]) + " and " +
                     std::to_string(file_index[static_cast<size_t>(first.second)]) + "); not a surface scan");
  return scan;
}

}  // namespace ledvae
