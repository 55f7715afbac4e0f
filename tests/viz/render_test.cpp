#include "viz/render.h"

#include <gtest/gtest.h>
#include <vtkImageData.h>
#include <vtkPNGReader.h>
#include <vtkSmartPointer.h>

#include <map>

#include "analysis/files.h"
#include "analysis/phantom.h"
#include "test_support.h"
#include "viz/display.h"

namespace ledvae {
namespace {

struct Image {
  int width = 0, height = 0;
  std::map<std::array<int, 3>, int> pixels_per_colour;
};

Image decode(const std::filesystem::path& png) {
  auto reader = vtkSmartPointer<vtkPNGReader>::New();
  reader->SetFileName(png.c_str());
  reader->Update();
  vtkImageData* data = reader->GetOutput();
  Image image;
  int dims[3];
  data->GetDimensions(dims);
  image.width = dims[0];
  image.height = dims[1];
  for (int y = 0; y < dims[1]; ++y)
    for (int x = 0; x < dims[0]; ++x) {
      auto* p = static_cast<unsigned char*>(data->GetScalarPointer(x, y, 0));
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

}  // namespace
}  // namespace ledvae
