#include "viz/latent_editor.h"

#include <gtest/gtest.h>
#include <vtkCoordinate.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkRendererCollection.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkSliderRepresentation2D.h>
#include <vtkSmartPointer.h>

#include "analysis/io/mesh_io.h"
#include "analysis/synthetic/phantom.h"
#include "test_support.h"
#include "viz/display.h"

namespace ledvae {
namespace {

// A left-button click at pixel (x, y) (VTK display coordinates, origin bottom left) through the interactor.
void click(vtkRenderWindowInteractor* interactor, int x, int y) {
  interactor->SetEventInformation(x, y, 0, 0);
  interactor->InvokeEvent(vtkCommand::MouseMoveEvent);
  interactor->InvokeEvent(vtkCommand::LeftButtonPressEvent);
  interactor->InvokeEvent(vtkCommand::LeftButtonReleaseEvent);
}

void press(vtkRenderWindowInteractor* interactor, char key) {
  const char sym[2] = {key, 0};
  interactor->SetKeyEventInformation(0, 0, key, 1, sym);
  interactor->InvokeEvent(vtkCommand::KeyPressEvent);
  interactor->InvokeEvent(vtkCommand::CharEvent);
}

// The pixel at fraction t along a slider's tube.
std::array<int, 2> along(vtkSliderRepresentation2D* rep, vtkViewport* viewport, double t) {
  const int* a = rep->GetPoint1Coordinate()->GetComputedDisplayValue(viewport);
  const int a0 = a[0], a1 = a[1];
  const int* b = rep->GetPoint2Coordinate()->GetComputedDisplayValue(viewport);
  return {static_cast<int>(a0 + t * (b[0] - a0)), static_cast<int>(a1 + t * (b[1] - a1))};
}

// The editor on a linear decoder whose latent (w, k) moves only region w's vertices, by k + 1 along z:
// clicks and keys go through the interactor, and the shape, the code and the files follow them.
TEST(LatentEditor, SlidersAndKeysDrivenThroughTheInteractor) {
  if (!display_available()) GTEST_SKIP() << "no X display; run the suite under xvfb-run -a";
  testing::ScratchDir dir;
  const Phantom phantom = make_phantom(3000);
  EditableModel model;
  model.template_mesh = phantom.mesh;
  model.kappa = 2;
  for (const auto& entry : phantom.palette) {  // a region: the vertices of its palette colour
    model.region_names.push_back(entry.name);
    model.region_vertices.emplace_back();
    for (Eigen::Index i = 0; i < phantom.mesh.C.rows(); ++i)
      if (phantom.mesh.C(i, 0) == entry.rgb[0] && phantom.mesh.C(i, 1) == entry.rgb[1] && phantom.mesh.C(i, 2) == entry.rgb[2])
        model.region_vertices.back().push_back(static_cast<int>(i));
  }
  const auto members = model.region_vertices;
  const Vertices base = phantom.mesh.V;
  model.generate = [members, base](const Eigen::VectorXd& z) {
    Vertices v = base;
    for (size_t w = 0; w < members.size(); ++w)
      for (int i : members[w]) v(i, 2) += 0.01 * (z[2 * w] + 2 * z[2 * w + 1]);
    return v;
  };
  EditorOptions options;
  options.width = 800;
  options.height = 600;
  options.save_folder = dir.path();
  LatentEditor editor(model, Eigen::VectorXd::Zero(2 * static_cast<Eigen::Index>(members.size())), options);
  vtkRenderWindowInteractor* interactor = editor.interactor();
  vtkRenderer* controls = nullptr;
  {
    auto* renderers = editor.window()->GetRenderers();
    renderers->InitTraversal();
    controls = renderers->GetNextItem();
  }
  ASSERT_NE(controls, nullptr);

  press(interactor, 'n');
  press(interactor, 'n');
  const int region = editor.selected_region();
  ASSERT_EQ(region, 2);
  const auto p = along(editor.latent_slider(1), controls, 0.85);  // latent 2 of region 3, towards +3
  click(interactor, p[0], p[1]);
  const double value = editor.code()[2 * region + 1];
  EXPECT_GT(value, 1.0) << "the click did not move the slider";
  EXPECT_DOUBLE_EQ(value, editor.latent_slider(1)->GetValue());
  for (Eigen::Index j = 0; j < editor.code().size(); ++j)
    if (j != 2 * region + 1) {
      EXPECT_EQ(editor.code()[j], 0.0) << j;
    }
  const Eigen::VectorXd moved = (editor.vertices() - editor.starting_vertices()).rowwise().norm();
  std::vector<char> inside(static_cast<size_t>(moved.size()), 0);
  for (int i : members[static_cast<size_t>(region)]) inside[static_cast<size_t>(i)] = 1;
  for (Eigen::Index i = 0; i < moved.size(); ++i)
    if (inside[static_cast<size_t>(i)]) {
      EXPECT_NEAR(moved[i], 0.02 * value, 1e-12);
    } else {
      EXPECT_EQ(moved[i], 0.0);
    }

  press(interactor, 'h');
  EXPECT_TRUE(editor.heat_map());
  press(interactor, 'p');
  press(interactor, 's');
  ASSERT_TRUE(std::filesystem::exists(dir / "screenshot_001.png"));
  const testing::PngImage shot = testing::read_png(dir / "screenshot_001.png");
  EXPECT_EQ(shot.width, 800);
  EXPECT_EQ(shot.height, 600);
  const Mesh saved = read_mesh(dir / "edited_001.ply");
  EXPECT_LT((saved.V - editor.vertices()).cwiseAbs().maxCoeff(), 1e-6);

  press(interactor, '0');
  EXPECT_EQ(editor.code().cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(editor.latent_slider(1)->GetValue(), 0.0);
  press(interactor, 'r');
  EXPECT_GT(editor.code().cwiseAbs().maxCoeff(), 0.0);
  EXPECT_DOUBLE_EQ(editor.latent_slider(0)->GetValue(), editor.code()[2 * region]);
  const auto q = along(editor.region_slider(), controls, 0.0);  // the region slider's low end: region 1
  click(interactor, q[0], q[1]);
  EXPECT_EQ(editor.selected_region(), 0);
}

TEST(LatentEditor, WithoutADisplayTheCliSaysSoInOneLine) {
  const testing::CommandResult r = testing::run_ledvae("edit --model nowhere", "env -u DISPLAY");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("cannot open an X display"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

}  // namespace
}  // namespace ledvae
