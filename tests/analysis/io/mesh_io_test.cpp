#include "analysis/io/mesh_io.h"

#include <gtest/gtest.h>

#include <vtkCellArray.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataWriter.h>
#include <vtkSmartPointer.h>

#include <cstring>
#include <fstream>

#include "analysis/core/errors.h"
#include "test_support.h"

namespace ledvae {
namespace {

using testing::ScratchDir;
using testing::write_text;

// A unit tetrahedron, 4 vertices in a fixed order, with distinct colours.
Mesh tetrahedron() {
  Mesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  m.F.resize(4, 3);
  m.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  m.C.resize(4, 4);
  m.C << 255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 128, 10, 20, 30, 255;
  return m;
}

template <typename T>
void put(std::string& s, T v, bool big) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big) std::reverse(b, b + sizeof(T));
  s.append(b, sizeof(T));
}

// Binary PLY written byte by byte here (not by our writer), in either endianness and with
// double coordinates and uint indices.
std::string binary_ply(bool big) {
  std::string s = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
                  "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                  "element face 4\nproperty list uchar uint vertex_indices\nend_header\n";
  const Mesh m = tetrahedron();
  for (int v = 0; v < 4; ++v) {
    for (int c = 0; c < 3; ++c) put<double>(s, m.V(v, c) + 0.125, big);
    for (int c = 0; c < 3; ++c) put<std::uint8_t>(s, m.C(v, c), big);
  }
  for (int f = 0; f < 4; ++f) {
    put<std::uint8_t>(s, 3, big);
    for (int c = 0; c < 3; ++c) put<std::uint32_t>(s, static_cast<std::uint32_t>(m.F(f, c)), big);
  }
  return s;
}

TEST(PlyReader, BinaryLittleAndBigEndianAgree) {
  for (bool big : {false, true}) {
    const Mesh m = parse_ply(binary_ply(big), "t.ply");
    const Mesh t = tetrahedron();
    ASSERT_EQ(m.vertex_count(), 4);
    EXPECT_TRUE(m.V.isApprox((t.V.array() + 0.125).matrix()));
    EXPECT_EQ(m.F, t.F);
    ASSERT_TRUE(m.has_colours());
    for (int v = 0; v < 4; ++v) {
      for (int c = 0; c < 3; ++c) EXPECT_EQ(m.C(v, c), t.C(v, c));
      EXPECT_EQ(m.C(v, 3), 255);  // no alpha in the file
    }
  }
}

TEST(PlyReader, AsciiWithAlphaAndExtraElements) {
  const std::string text =
      "ply\nformat ascii 1.0\ncomment hi\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\nproperty float quality\n"
      "element face 1\nproperty list uchar int vertex_indices\nelement edge 1\nproperty int vertex1\nproperty int vertex2\n"
      "end_header\n0 0 0 1 2 3 4 0.5\n1 0 0 5 6 7 8 0.5\n0 1 0 9 10 11 12 0.5\n3 2 1 0\n0 1\n";
  const Mesh m = parse_ply(text, "a.ply");
  ASSERT_EQ(m.vertex_count(), 3);
  EXPECT_EQ(m.F(0, 0), 2);
  EXPECT_EQ(m.F(0, 2), 0);
  EXPECT_EQ(m.C(2, 3), 12);
  EXPECT_EQ(m.V(1, 0), 1.0);
}

TEST(PlyReader, RefusesNonTriangleNamingTheFace) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n4 0 1 3 2\n";
  try {
    parse_ply(text, "quad.ply");
    FAIL() << "a quad was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("quad.ply: face 1 has 4 vertices"), std::string::npos) << e.what();
  }
}

TEST(PlyReader, TruncatedFileNamesWhatIsMissing) {
  std::string bytes = binary_ply(false);
  bytes.resize(bytes.size() - 7);
  try {
    parse_ply(bytes, "cut.ply");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cut.ply: file is truncated: face 3 of 4"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_ply("ply\nformat ascii 1.0\nelement vertex 2\n", "h.ply"), InputError);
  EXPECT_THROW(parse_ply("solid x\n", "h.ply"), InputError);
}

// A header that claims far more vertices than the file could hold is refused before any allocation
// (it used to end in std::bad_alloc, exit 1).
TEST(PlyReader, RefusesCountsTheFileCannotHold) {
  testing::ScratchDir dir;
  testing::write_text(dir / "huge.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\n"
                                        "property float y\nproperty float z\nelement face 0\nproperty list uchar int vertex_indices\n"
                                        "end_header\n" + std::string(36, '\0'));
  try {
    read_mesh(dir / "huge.ply");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("huge.ply: the header declares 1000000000000 vertex, 0 face, which need at least 1.2e+13 bytes, "
                                         "but only 36 follow the header"),
              std::string::npos)
        << e.what();
  }
  if (!testing::ledvae_binary_built()) return;
  const auto r = testing::run_ledvae("render --mesh " + (dir / "huge.ply").string() + " --out " + (dir / "x.png").string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
}

// Found by fuzzing: an element without properties takes no bytes, so the size check let a header
// declare two billion of them and the reader walked them for minutes; such a header is refused, as is
// an element line with anything after its count.
TEST(PlyReader, RefusesRecordsWithoutPropertiesAndTrailingWords) {
  testing::ScratchDir dir;
  const std::string tail = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                           "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  testing::write_text(dir / "empty.ply", "ply\nformat ascii 1.0\nelement nothing 2011161626\n" + tail);
  testing::write_text(dir / "trailing.ply", "ply\nformat ascii 1.0\nelement vertex 3ply\n" + tail.substr(tail.find('\n') + 1));
  testing::write_text(dir / "float_count.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                               "property float z\nelement face 1\nproperty list float int vertex_indices\nend_header\n"
                                               "0 0 0\n1 0 0\n0 1 0\nnan 0 1 2\n");
  testing::write_text(dir / "huge_length.ply", "ply\nformat ascii 1.0\n" + tail.substr(0, tail.find("end_header\n") + 11) +
                                                "0 0 0\n1 0 0\n0 1 0\n7777777777777777777777777777777 0 1 2\n");
  for (const auto& [name, needle] : {std::pair<std::string, std::string>{"empty.ply", "element 'nothing' declares 2011161626 records but no properties"},
                                     {"trailing.ply", "header line 3: malformed element line"},
                                     {"float_count.ply", "list length type 'float' is not an integer type"},
                                     {"huge_length.ply", "is not a count"}}) {
    try {
      read_mesh(dir / name);
      ADD_FAILURE() << name << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  }
  testing::write_text(dir / "good.ply", "ply\nformat ascii 1.0\n" + tail);
  EXPECT_EQ(read_mesh(dir / "good.ply").F.rows(), 1);
}

// VTK allocates what a header declares: NumberOfPoints="10^12" in a 400-byte VTP ended in std::bad_alloc
// (exit 1). Counts the file cannot hold are refused first, for both VTK formats.
TEST(VtkReader, RefusesCountsTheFileCannotHold) {
  testing::ScratchDir dir;
  testing::write_text(dir / "huge.vtp",
                      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\"><PolyData><Piece "
                      "NumberOfPoints=\"1000000000000\" NumberOfPolys=\"1\"><Points><DataArray type=\"Float32\" "
                      "NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 0 0 1 0</DataArray></Points><Polys><DataArray "
                      "type=\"Int32\" Name=\"connectivity\" format=\"ascii\">0 1 2</DataArray><DataArray type=\"Int32\" "
                      "Name=\"offsets\" format=\"ascii\">3</DataArray></Polys></Piece></PolyData></VTKFile>\n");
  testing::write_text(dir / "huge.vtk", "# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 1000000000000 float\n"
                                        "0 0 0 1 0 0 0 1 0\nPOLYGONS 1 4\n3 0 1 2\n");
  for (const char* name : {"huge.vtp", "huge.vtk"}) {
    try {
      read_mesh(dir / name);
      ADD_FAILURE() << name << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string(name) + ": the header declares 1000000000000 points and 1 polygons, which need "
                                                               "at least 3e+12 bytes, but the file has"),
                std::string::npos)
          << e.what();
    }
    if (!testing::ledvae_binary_built()) continue;
    const auto r = testing::run_ledvae("render --mesh " + (dir / name).string() + " --out " + (dir / "x.png").string());
    EXPECT_EQ(r.exit_code, 3) << r.output;
  }
}

TEST(PlyReader, RejectsOutOfRangeIndices) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n";
  EXPECT_THROW(parse_ply(text, "i.ply"), InputError);
}

TEST(PlyWriter, RoundTripsBinaryAndAsciiWithScalars) {
  ScratchDir dir;
  const Mesh t = tetrahedron();
  PlyWriteOptions o;
  o.scalars.push_back({"displacement", Eigen::Vector4d(0.5, -1, 2, 0)});
  write_ply(dir / "b.ply", t, o);
  o.binary = false;
  o.double_precision = true;
  write_ply(dir / "a.ply", t, o);
  for (const char* name : {"b.ply", "a.ply"}) {
    const Mesh m = read_ply(dir / name);
    EXPECT_EQ(m.V, t.V) << name;
    EXPECT_EQ(m.F, t.F) << name;
    EXPECT_EQ(m.C, t.C) << name;
  }
  // No temporary files are left behind.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 2);
}

TEST(ObjReader, IgnoresTexturesAndNormalsAndKeepsVertexOrder) {
  ScratchDir dir;
  write_text(dir / "m.obj",
             "# comment\nv 0 0 0\nvt 0.5 0.5\nv 1 0 0\nvn 0 0 1\nv 0 1 0\nv 0 0 1\n"
             "f 1/1/1 3/1/1 2/1/1\nf 1//1 2//1 4//1\nf -4 -1 -2\nf 2 3 4\n");
  const Mesh m = read_obj(dir / "m.obj");
  const Mesh t = tetrahedron();
  EXPECT_EQ(m.V, t.V);
  EXPECT_EQ(m.F, t.F);
  write_obj(dir / "w.obj", t);
  EXPECT_EQ(read_obj(dir / "w.obj").F, t.F);
  write_text(dir / "q.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  try {
    read_obj(dir / "q.obj");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 5: face 0 has 4 vertices"), std::string::npos) << e.what();
  }
}

TEST(VtkReader, LegacyAndXmlPolyData) {
  ScratchDir dir;
  write_text(dir / "m.vtk",
             "# vtk DataFile Version 3.0\ntetra\nASCII\nDATASET POLYDATA\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
             "POLYGONS 4 16\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  write_text(dir / "m.vtp",
             "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
             "<PolyData><Piece NumberOfPoints=\"4\" NumberOfPolys=\"4\">\n"
             "<Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points>\n"
             "<Polys><DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">0 2 1 0 1 3 0 3 2 1 2 3</DataArray>\n"
             "<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">3 6 9 12</DataArray></Polys>\n"
             "</Piece></PolyData></VTKFile>\n");
  const Mesh t = tetrahedron();
  for (const char* name : {"m.vtk", "m.vtp"}) {
    const Mesh m = read_mesh(dir / name);
    EXPECT_EQ(m.V, t.V) << name;
    EXPECT_EQ(m.F, t.F) << name;
  }
}

// VTK 9's own writer (the 5.1 OFFSETS/CONNECTIVITY layout, ASCII and BINARY) passes our check of the
// geometry sections; truncated or out-of-range sections are refused before VTK's reader sees them (it
// dereferenced null on a POLYGONS section that ended early: a fuzzing finding).
TEST(VtkReader, LegacyFilesOfVtksWriterReadAndBrokenSectionsAreRefused) {
  ScratchDir dir;
  const Mesh t = tetrahedron();
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  auto points = vtkSmartPointer<vtkPoints>::New();
  for (Eigen::Index i = 0; i < t.V.rows(); ++i) points->InsertNextPoint(t.V(i, 0), t.V(i, 1), t.V(i, 2));
  auto cells = vtkSmartPointer<vtkCellArray>::New();
  for (Eigen::Index f = 0; f < t.F.rows(); ++f) {
    const vtkIdType ids[3] = {t.F(f, 0), t.F(f, 1), t.F(f, 2)};
    cells->InsertNextCell(3, ids);
  }
  poly->SetPoints(points);
  poly->SetPolys(cells);
  for (const bool binary : {false, true}) {
    const std::filesystem::path file = dir / (binary ? "written_binary.vtk" : "written_ascii.vtk");
    auto writer = vtkSmartPointer<vtkPolyDataWriter>::New();
    writer->SetInputData(poly);
    writer->SetFileName(file.c_str());
    if (binary) writer->SetFileTypeToBinary();
    ASSERT_EQ(writer->Write(), 1);
    const Mesh m = read_mesh(file);
    EXPECT_TRUE(m.V.isApprox(t.V)) << file;
    EXPECT_EQ(m.F, t.F) << file;
  }
  const std::string head = "# vtk DataFile Version 3.0\ntetra\nASCII\nDATASET POLYDATA\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n";
  for (const auto& [body, needle] : {std::pair<std::string, std::string>{"POLYGONS 4 16\n3 0 2 1\n3 0 1 3\n3 0 1 2 3\n", "POLYGONS"},
                                     {"POLYGONS 1 4\n3 0 1 9\n", "point id 9.000000 is not one of the 4 points"},
                                     {"POLYGONS 2 4\n3 0 1 2\n", "2 cells declared, 1 given"},
                                     {"POLYGONS 1 8\n3 0 1 2\n3 0 1 3\n", "size 8 declared, its 1 cells take 4"}}) {
    write_text(dir / "broken.vtk", head + body);
    try {
      read_mesh(dir / "broken.vtk");
      ADD_FAILURE() << body << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  }
}

TEST(MeshReader, RefusesStlAndUnknownFormats) {
  ScratchDir dir;
  write_text(dir / "m.stl", "solid x\nendsolid x\n");
  EXPECT_THROW(read_mesh(dir / "m.stl"), InputError);
  EXPECT_THROW(read_mesh(dir / "m.xyz"), InputError);
  EXPECT_THROW(read_mesh(dir / "missing.ply"), InputError);
}

}  // namespace
}  // namespace ledvae
