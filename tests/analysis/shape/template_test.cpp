#include "analysis/shape/template.h"

#include <gtest/gtest.h>

#include <map>
#include <numeric>

#include "analysis/io/csv.h"
#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/hash.h"
#include "test_support.h"

namespace ledvae {
namespace {

std::vector<int> feature_sizes(const Template& t) {
  std::vector<int> s;
  for (const auto& r : t.regions()) s.push_back(static_cast<int>(r.feature.size()));
  return s;
}

int boundary_edges(const Mesh& m) {
  std::map<std::pair<int, int>, int> uses;
  for (int f = 0; f < m.face_count(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = m.F(f, c), b = m.F(f, (c + 1) % 3);
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  int boundary = 0;
  for (const auto& [edge, n] : uses) boundary += n == 1;
  return boundary;
}

// Counts measured on the released UHM template of Foti et al. 2023.
TEST(SharedTemplates, UhmRegionsMatchTheReleasedCounts) {
  LEDVAE_REQUIRE_SHARED_TEMPLATE(file, "head_uhm71926.ply");
  TemplateOptions o;
  o.palette = file.parent_path() / "head_uhm71926.regions.csv";
  const Template t = load_template(file, o);
  EXPECT_EQ(t.vertex_count(), 71926);
  EXPECT_EQ(t.mesh.face_count(), 143232);
  EXPECT_EQ(t.edges.rows(), 215160);
  EXPECT_EQ(boundary_edges(t.mesh), 624);
  EXPECT_EQ(feature_sizes(t),
            (std::vector<int>{17116, 5827, 3163, 9520, 7248, 5896, 3269, 1272, 1558, 6220, 1458, 5797}));
  std::vector<int> contours;
  std::vector<std::string> names;
  int feature_total = 0, contour_total = 0;
  for (const auto& r : t.regions()) {
    contours.push_back(static_cast<int>(r.contour.size()));
    names.push_back(r.name);
    feature_total += static_cast<int>(r.feature.size());
    contour_total += static_cast<int>(r.contour.size());
  }
  EXPECT_EQ(contours, (std::vector<int>{384, 193, 416, 223, 403, 251, 246, 252, 291, 346, 306, 271}));
  EXPECT_EQ(feature_total, 68344);
  EXPECT_EQ(contour_total, 3582);
  EXPECT_TRUE(t.segmentation.dropped.empty());
  EXPECT_EQ(names, (std::vector<std::string>{"eyes", "ears", "temporal", "neck", "back", "mouth", "chin", "cheeks",
                                             "cheekbones", "forehead", "jaw", "nose"}));
  const Rgba eyes{28, 80, 81, 255};
  EXPECT_EQ(t.regions()[0].colour, eyes);
  // Component counts of the feature subgraphs, measured on the same template.
  std::vector<int> components;
  for (const auto& r : t.regions()) {
    int c = 0;
    subgraph_components(r.feature, t.adjacency, &c);
    components.push_back(c);
  }
  EXPECT_EQ(components, (std::vector<int>{2, 2, 3, 1, 3, 1, 1, 2, 2, 1, 2, 1}));
  EXPECT_EQ(t.sha256, sha256_hex(read_file_bytes(file)));
}

TEST(SharedTemplates, FlameRegionsWithAndWithoutContours) {
  LEDVAE_REQUIRE_SHARED_TEMPLATE(file, "head_flame5023.ply");
  TemplateOptions o;
  o.palette = file.parent_path() / "head_flame5023.regions.csv";
  const Template t = load_template(file, o);
  EXPECT_EQ(t.vertex_count(), 5023);
  EXPECT_EQ(t.mesh.face_count(), 9976);
  EXPECT_EQ(boundary_edges(t.mesh), 62);
  EXPECT_EQ(feature_sizes(t), (std::vector<int>{1144, 270, 74, 1839, 243, 375, 50, 27, 329, 10, 73, 15}));
  EXPECT_EQ(t.segmentation.dropped.size(), 10u);  // 22 colours, 10 stray single-vertex contour colours
  for (const auto& d : t.segmentation.dropped) EXPECT_LT(d.feature_count, kMinimumFeatureVertices);
  EXPECT_EQ(t.regions()[0].name, "ears");
  EXPECT_EQ(t.regions()[11].name, "jaw");
  o.include_contours = true;
  const Template c = load_template(file, o);
  EXPECT_EQ(feature_sizes(c), (std::vector<int>{1195, 301, 119, 1911, 301, 427, 116, 82, 363, 46, 105, 47}));
  for (const auto& r : c.regions()) EXPECT_TRUE(std::is_sorted(r.feature.begin(), r.feature.end()));
}

TEST(SharedTemplates, StarBodyDropsInterpolatedColours) {
  LEDVAE_REQUIRE_SHARED_TEMPLATE(file, "body_star6890.ply");
  const Template t = load_template(file);
  EXPECT_EQ(t.vertex_count(), 6890);
  EXPECT_EQ(t.mesh.face_count(), 13776);
  EXPECT_EQ(boundary_edges(t.mesh), 0);
  EXPECT_EQ(feature_sizes(t), (std::vector<int>{1224, 245, 610, 172, 391, 190, 348, 272, 425, 1481, 472}));
  EXPECT_EQ(t.region_count() + static_cast<int>(t.segmentation.dropped.size()), 123);
  int dropped_vertices = 0, grey_features = -1;
  for (const auto& d : t.segmentation.dropped) {
    dropped_vertices += d.feature_count + d.contour_count;
    if (d.key == "150,150,150,255") grey_features = d.feature_count;
  }
  EXPECT_EQ(dropped_vertices, 149);
  EXPECT_EQ(grey_features, 1);
  EXPECT_EQ(t.regions()[0].name, "region_00");
}

// A 3 x 3 grid of vertices (two triangles per cell) for hand-checked segmentations.
Mesh grid3() {
  Mesh m;
  m.V.resize(9, 3);
  for (int i = 0; i < 9; ++i) m.V.row(i) << i % 3, i / 3, 0;
  m.F.resize(8, 3);
  int f = 0;
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x) {
      const int a = 3 * y + x;
      m.F.row(f++) << a, a + 1, a + 4;
      m.F.row(f++) << a, a + 4, a + 3;
    }
  return m;
}

TEST(Regions, FeatureContourAndFirstAppearanceOrderByHand) {
  Mesh m = grid3();
  m.C.resize(9, 4);
  // Vertex 8 (top right) is blue, every other vertex red. Edges of vertex 8: 5, 7, 4.
  for (int v = 0; v < 9; ++v) m.C.row(v) << 200, 0, 0, 255;
  m.C.row(8) << 0, 0, 200, 255;
  const Template t = make_template(m, {}, "grid");
  ASSERT_EQ(t.region_count(), 1);  // blue has no feature vertex: dropped
  EXPECT_EQ(t.regions()[0].feature, (std::vector<int>{0, 1, 2, 3, 6}));
  EXPECT_EQ(t.regions()[0].contour, (std::vector<int>{4, 5, 7}));
  ASSERT_EQ(t.segmentation.dropped.size(), 1u);
  EXPECT_EQ(t.segmentation.dropped[0].key, "0,0,200,255");
  EXPECT_EQ(t.segmentation.dropped[0].contour_count, 1);
}

TEST(Regions, LabelFileAndPalette) {
  testing::ScratchDir dir;
  // Columns x = 0, 1 are "left", x = 2 "right" except vertex 8, which is unlabelled.
  testing::write_text(dir / "labels.csv", "vertex,region\n0,left\n3,left\n6,left\n1,left\n4,left\n7,left\n2,right\n5,right\n");
  testing::write_text(dir / "palette.csv", "name,red,green,blue\nleft,1,2,3\n");
  TemplateOptions o;
  o.labels = dir / "labels.csv";
  o.palette = dir / "palette.csv";
  const Template t = make_template(grid3(), o, "grid");
  ASSERT_EQ(t.region_count(), 1);
  EXPECT_EQ(t.regions()[0].name, "left");
  EXPECT_EQ(t.regions()[0].feature, (std::vector<int>{0, 3, 6}));
  EXPECT_EQ(t.regions()[0].contour, (std::vector<int>{1, 4, 7}));
  const Rgba c{1, 2, 3, 255};
  EXPECT_EQ(t.regions()[0].colour, c);
  ASSERT_EQ(t.segmentation.dropped.size(), 1u);
  EXPECT_EQ(t.segmentation.dropped[0].key, "right");
  o.include_contours = true;
  EXPECT_EQ(make_template(grid3(), o, "grid").regions()[0].feature, (std::vector<int>{0, 1, 3, 4, 6, 7}));
  testing::write_text(dir / "bad.csv", "vertex,region\n0,a\n9,b\n");
  o.labels = dir / "bad.csv";
  o.palette.clear();
  EXPECT_THROW(make_template(grid3(), o, "grid"), InputError);
}

TEST(Regions, PaletteColourMissingFromTemplateIsAnError) {
  testing::ScratchDir dir;
  Mesh m = grid3();
  m.C.resize(9, 4);
  for (int v = 0; v < 9; ++v) m.C.row(v) << 200, 0, 0, 255;
  testing::write_text(dir / "palette.csv", "name,red,green,blue\nface,200,0,0\nghost,9,9,9\n");
  TemplateOptions o;
  o.palette = dir / "palette.csv";
  try {
    make_template(m, o, "grid");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'ghost' has colour 9,9,9, which no vertex of the template has"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(make_template(grid3(), {}, "grid"), InputError);  // no colours, no labels
}

}  // namespace
}  // namespace ledvae
