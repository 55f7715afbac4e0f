#include "viz/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/io/mesh_io.h"
#include "analysis/synthetic/phantom.h"
#include "test_support.h"
#include "viz/display.h"

namespace ledvae {
namespace {

struct Image {
  int width = 0, height = 0;
  std::map<std::array<int, 3>, int> pixels_per_colour;
};

Image decode(const std::filesystem::path& png) {
  const testing::PngImage png_image = testing::read_png(png);
  Image image;
  image.width = png_image.width;
  image.height = png_image.height;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const unsigned char* p = png_image.at(x, y);
      ++image.pixels_per_colour[{p[0], p[1], p[2]}];
    }
  return image;
}

TEST(Render, PhantomShowsItsRegionColoursAndIsDeterministic) {
  if (!display_available()) GTEST_SKIP() << "no X display; run the suite under xvfb-run -a";
  testing::ScratchDir dir;
  const Phantom phantom = make_phantom(5000);
  RenderOptions o;
  o.width = 320;
  o.height = 240;
  o.lighting = false;
  o.camera = CameraPreset::Front;
  render_mesh_png(phantom.mesh, dir / "a.png", o);
  render_mesh_png(phantom.mesh, dir / "b.png", o);
  const Image image = decode(dir / "a.png");
  EXPECT_EQ(image.width, 320);
  EXPECT_EQ(image.height, 240);
  int visible = 0;
  for (const auto& e : phantom.palette)
    visible += image.pixels_per_colour.count({e.rgb[0], e.rgb[1], e.rgb[2]}) &&
               image.pixels_per_colour.at({e.rgb[0], e.rgb[1], e.rgb[2]}) >= 20;
  EXPECT_GE(visible, 10);
  EXPECT_EQ(read_file_bytes(dir / "a.png"), read_file_bytes(dir / "b.png"));
}

TEST(Render, WithoutADisplayTheCliSaysSoInOneLine) {
  testing::ScratchDir dir;
  ASSERT_EQ(testing::run_ledvae("phantom --out " + (dir / "ph").string()).exit_code, 0);
  const testing::CommandResult r = testing::run_ledvae(
      "render --mesh " + (dir / "ph" / "phantom.ply").string() + " --out " + (dir / "x.png").string(), "env -u DISPLAY");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("cannot open an X display"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("xvfb-run -a"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
}

// A signed field (x, left to right: symmetric on the phantom) through the diverging map: both ends of the map are on the head,
// the scalar bar (right-hand 20 % of the image) shows the ramp, and the pixels are the same twice.
TEST(Render, HeatMapHasItsScalarBarAndIsDeterministic) {
  if (!display_available()) GTEST_SKIP() << "no X display; run the suite under xvfb-run -a";
  testing::ScratchDir dir;
  const Phantom phantom = make_phantom(5000);
  RenderOptions o;
  o.width = 400;
  o.height = 300;
  o.lighting = false;
  o.camera = CameraPreset::Front;
  ScalarField field;
  field.values = phantom.mesh.V.col(0) - Eigen::VectorXd::Constant(phantom.mesh.V.rows(), phantom.mesh.V.col(0).mean());
  field.map = ColourMap::Diverging;
  field.title = "x (units)";
  o.field = field;
  render_mesh_png(phantom.mesh, dir / "a.png", o);
  render_mesh_png(phantom.mesh, dir / "b.png", o);
  EXPECT_EQ(read_file_bytes(dir / "a.png"), read_file_bytes(dir / "b.png"));
  const testing::PngImage image = testing::read_png(dir / "a.png");
  ASSERT_EQ(image.width, 400);
  ASSERT_EQ(image.height, 300);
  const Rgb blue = map_colour(ColourMap::Diverging, 0.0), red = map_colour(ColourMap::Diverging, 1.0);
  auto near = [](const unsigned char* p, const Rgb& c) {
    return std::abs(p[0] - c[0]) + std::abs(p[1] - c[1]) + std::abs(p[2] - c[2]) < 40;
  };
  int bar_blue = 0, bar_red = 0, head_blue = 0, head_red = 0, non_white = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const unsigned char* p = image.at(x, y);
      const bool in_bar = x > 0.80 * image.width;
      non_white += p[0] < 240 || p[1] < 240 || p[2] < 240;
      if (near(p, blue)) ++(in_bar ? bar_blue : head_blue);
      if (near(p, red)) ++(in_bar ? bar_red : head_red);
    }
  EXPECT_GT(bar_blue, 20);
  EXPECT_GT(bar_red, 20);
  EXPECT_GT(head_blue, 50);
  EXPECT_GT(head_red, 50);
  EXPECT_GT(non_white, image.width * image.height / 10);
}

// 2 x 3 grid: region colours, a shifted copy, a field. Each cell shows a head, the labels are drawn in the
// margins (dark pixels in the label column and header row), the layout has the requested size.
TEST(Render, GridHasItsLabelsAndEveryCellShowsAHead) {
  if (!display_available()) GTEST_SKIP() << "no X display; run the suite under xvfb-run -a";
  testing::ScratchDir dir;
  const Phantom phantom = make_phantom(5000);
  GridOptions o;
  o.cell_width = 160;
  o.cell_height = 140;
  o.lighting = false;
  o.camera = CameraPreset::Front;
  o.title = "grid";
  o.row_labels = {"nose_1", "chin_2"};
  o.column_labels = {"-3", "+3", "distance"};
  ScalarField field;
  field.values = phantom.mesh.V.col(1);
  field.title = "y";
  std::vector<std::vector<GridCell>> cells(2);
  for (auto& row : cells) {
    row.push_back({phantom.mesh.V, phantom.mesh.C, std::nullopt, &row == &cells[0] ? "caption" : ""});
    Vertices shifted = phantom.mesh.V;
    shifted.col(1) *= 0.8;
    row.push_back({shifted, Colours(), std::nullopt, ""});
    row.push_back({phantom.mesh.V, Colours(), field, ""});
  }
  render_grid_png(phantom.mesh, cells, dir / "grid.png", o);
  const GridLayout g = grid_layout(o, 2, 3);
  EXPECT_EQ(g.width, g.label_width + 3 * 160);
  EXPECT_EQ(g.height, g.title_height + g.header_height + 2 * 140);
  const testing::PngImage image = testing::read_png(dir / "grid.png");
  ASSERT_EQ(image.width, g.width);
  ASSERT_EQ(image.height, g.height);
  auto dark_in = [&](int x0, int x1, int y0, int y1) {  // y from the top of the image
    int n = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const unsigned char* p = image.at(x, y);
        n += p[0] < 200 || p[1] < 200 || p[2] < 200;
      }
    return n;
  };
  const int top = g.title_height + g.header_height;
  EXPECT_GT(dark_in(0, g.label_width, top, top + 140), 30) << "row label";
  EXPECT_GT(dark_in(g.label_width, g.width, g.title_height, top), 30) << "column labels";
  EXPECT_GT(dark_in(0, g.width, 0, g.title_height), 20) << "title";
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c)
      EXPECT_GT(dark_in(g.label_width + c * 160, g.label_width + (c + 1) * 160, top + r * 140, top + (r + 1) * 140), 160 * 140 / 20)
          << "cell " << r << "," << c;
  // the caption sits at the top of its own cell (row 0, column 0) only
  EXPECT_GT(dark_in(g.label_width, g.label_width + 160, top, top + 16), 10) << "caption";
  EXPECT_EQ(dark_in(g.label_width, g.label_width + 160, top + 140, top + 140 + 16), 0) << "no caption in row 1";
  EXPECT_EQ(dark_in(g.label_width + 160, g.label_width + 320, top, top + 16), 0) << "no caption in column 1";
  EXPECT_THROW(render_grid_png(phantom.mesh, {}, dir / "empty.png", o), InputError);
}

TEST(ColourMaps, EndsAndMiddle) {
  EXPECT_EQ(map_colour(ColourMap::Diverging, 0.5), (Rgb{247, 247, 247}));
  EXPECT_EQ(map_colour(ColourMap::Diverging, -3.0), map_colour(ColourMap::Diverging, 0.0));
  EXPECT_EQ(map_colour(ColourMap::Sequential, 1.0), (Rgb{240, 249, 33}));
  ScalarField f;
  f.values = Eigen::Vector3d(-2.0, 0.0, 1.0);
  f.map = ColourMap::Diverging;
  double lo = 0, hi = 0;
  const Colours c = field_colours(f, &lo, &hi);
  EXPECT_DOUBLE_EQ(lo, -2.0);
  EXPECT_DOUBLE_EQ(hi, 2.0);
  EXPECT_EQ(c(1, 0), 247);  // 0 is the middle of a diverging scale
  EXPECT_THROW(parse_colour_map("rainbow"), UsageError);
}

// What `render` reads from files (the command and a library caller share these).
TEST(RenderInputs, AVertexFieldColumnIsOneRowPerVertexWithNa) {
  testing::ScratchDir dir;
  testing::write_text(dir / "f.csv", "vertex,d\n0,1.5\n1,NA\n2,-2\n");
  const ScalarField f = read_vertex_field((dir / "f.csv").string() + ":d", 3);
  ASSERT_EQ(f.values.size(), 3);
  EXPECT_EQ(f.values[0], 1.5);
  EXPECT_TRUE(std::isnan(f.values[1]));
  EXPECT_EQ(f.values[2], -2.0);
  EXPECT_EQ(f.title, "d");
  const std::string wrong = testing::input_error_of([&] { read_vertex_field((dir / "f.csv").string() + ":d", 4); });
  EXPECT_NE(wrong.find("f.csv: 3 rows for a mesh of 4 vertices"), std::string::npos) << wrong;
  EXPECT_THROW(read_vertex_field((dir / "f.csv").string(), 3), UsageError);
}

TEST(RenderInputs, FacesFromATemplateOfTheSameSize) {
  testing::ScratchDir dir;
  const Phantom phantom = make_phantom(500);
  Mesh points = phantom.mesh;
  points.F.resize(0, 3);
  points.C.resize(0, 3);
  write_ply(dir / "points.ply", points);
  write_ply(dir / "template.ply", phantom.mesh);
  EXPECT_NE(testing::input_error_of([&] { read_mesh_with_faces_from(dir / "points.ply", ""); }).find("has no faces"), std::string::npos);
  const Mesh m = read_mesh_with_faces_from(dir / "points.ply", dir / "template.ply");
  EXPECT_EQ(m.F, phantom.mesh.F);
  EXPECT_EQ(m.C.rows(), phantom.mesh.V.rows());
  Mesh fewer = points;
  fewer.V.conservativeResize(fewer.V.rows() - 1, 3);
  write_ply(dir / "fewer.ply", fewer);
  EXPECT_NE(testing::input_error_of([&] { read_mesh_with_faces_from(dir / "fewer.ply", dir / "template.ply"); }).find("the template has"),
            std::string::npos);
}

TEST(RenderInputs, ImageSizeIsChecked) {
  RenderOptions o;
  o.width = 15;
  EXPECT_THROW(check_render_size(o), UsageError);
  o.width = 8193;
  EXPECT_THROW(check_render_size(o), UsageError);
  o.width = 16;
  o.height = 8192;
  EXPECT_NO_THROW(check_render_size(o));
  EXPECT_THROW(render_mesh_image(make_phantom(500).mesh, RenderOptions{10, 10}), UsageError);  // before any display is needed
}

}  // namespace
}  // namespace ledvae
