#include <gtest/gtest.h>

#include <cstdint>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "analysis/core/errors.h"
#include "analysis/io/mesh_io.h"
#include "test_support.h"

namespace ledvae {
namespace {

// A tetrahedron: 4 vertices, 4 outward faces.
Mesh tetrahedron() {
  Mesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  m.F.resize(4, 3);
  m.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  return m;
}

TEST(Stl, BinaryRoundTripWeldsTheTwelveCornersIntoFourVertices) {
  testing::ScratchDir dir;
  write_stl(dir / "t.stl", tetrahedron());
  EXPECT_EQ(std::filesystem::file_size(dir / "t.stl"), 84u + 50u * 4u);
  const Mesh m = read_stl(dir / "t.stl");
  ASSERT_EQ(m.V.rows(), 4);
  ASSERT_EQ(m.F.rows(), 4);
  const Mesh t = tetrahedron();
  // Vertices in the order first met: the corners of facet 0 are t's vertices 0, 2, 1.
  EXPECT_EQ(m.V.row(0), t.V.row(0));
  EXPECT_EQ(m.V.row(1), t.V.row(2));
  EXPECT_EQ(m.V.row(2), t.V.row(1));
  for (Eigen::Index f = 0; f < 4; ++f)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(m.V.row(m.F(f, c)), t.V.row(t.F(f, c)));
}

TEST(Stl, AsciiFacetsAreReadAndADegenerateFacetDropped) {
  const std::string text =
      "solid demo\n"
      " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n  endloop\n endfacet\n"
      " facet normal 0 0 1\n  outer loop\n   vertex 1 0 0\n   vertex 1 1 0\n   vertex 0 1 0\n  endloop\n endfacet\n"
      " facet normal 0 0 0\n  outer loop\n   vertex 1 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n  endloop\n endfacet\n"
      "endsolid demo\n";
  const Mesh m = parse_stl(text, "demo.stl");
  EXPECT_EQ(m.V.rows(), 4);
  EXPECT_EQ(m.F.rows(), 2);
}

TEST(Stl, ATruncatedBinaryFileOrABadNumberIsRefusedWithItsPlace) {
  std::string bytes(84 + 50, '\0');
  const std::uint32_t count = 7;  // claims 7 facets, holds 1
  std::memcpy(bytes.data() + 80, &count, 4);
  try {
    parse_stl(bytes, "scan.stl");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("declares 7 facets"), std::string::npos) << e.what();
  }
  try {
    parse_stl("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 zero\n", "bad.stl");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.stl: line 4"), std::string::npos) << e.what();
  }
}

TEST(ReadScan, UnusedVerticesAreDroppedAndAPointCloudOrATinyMeshRefused) {
  testing::ScratchDir dir;
  Mesh m = tetrahedron();
  m.V.conservativeResize(5, 3);
  m.V.row(4) << 9, 9, 9;  // in no face
  write_ply(dir / "t.ply", m);
  EXPECT_EQ(read_scan(dir / "t.ply", 4).V.rows(), 4);
  EXPECT_THROW(read_scan(dir / "t.ply"), InputError);  // 4 vertices < 100
  Mesh cloud;
  cloud.V = m.V;
  cloud.F.resize(0, 3);
  write_ply(dir / "cloud.ply", cloud);
  try {
    read_scan(dir / "cloud.ply", 4);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no faces"), std::string::npos) << e.what();
  }
}

TEST(ScanSurface, AMeshInMemoryGetsTheFileChecksAndAFaceOutOfRangeIsNamed) {
  testing::ScratchDir dir;
  Mesh m = tetrahedron();
  m.V.conservativeResize(5, 3);
  m.V.row(4) << 9, 9, 9;  // in no face
  write_ply(dir / "t.ply", m);
  const Mesh from_file = read_scan(dir / "t.ply", 4), in_memory = scan_surface(m, "array", 4);
  EXPECT_EQ(in_memory.V, from_file.V);
  EXPECT_EQ(in_memory.F, from_file.F);
  m.F(2, 1) = 7;  // a file reader refuses this while parsing; an array reaches scan_surface as it is
  try {
    scan_surface(m, "array", 4);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "array: face 2 refers to vertex 7, not one of the 5 points");
  }
}

TEST(ReadScan, ManyEdgesOfMoreThanTwoFacesAreNotASurface) {
  testing::ScratchDir dir;
  Mesh fan;
  fan.V.resize(12, 3);
  fan.F.resize(10, 3);
  fan.V.row(0) << 0, 0, 0;
  fan.V.row(1) << 1, 0, 0;
  for (int k = 0; k < 10; ++k) {  // ten triangles on the same edge 0-1
    fan.V.row(2 + k) << 0.5, std::cos(0.6 * k), std::sin(0.6 * k);
    fan.F.row(k) << 0, 1, 2 + k;
  }
  write_ply(dir / "fan.ply", fan);
  try {
    read_scan(dir / "fan.ply", 4);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("shared by more than two faces"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ledvae
