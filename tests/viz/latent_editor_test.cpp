#include "viz/latent_editor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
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

// The phantom's regions and a linear decoder whose latent (w, k) moves only region w's vertices, by
// 0.01 (k + 1) along z.
EditableModel linear_phantom_model() {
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
  return model;
}

// The editor on a linear decoder whose latent (w, k) moves only region w's vertices, by k + 1 along z:
// clicks and keys go through the interactor, and the shape, the code and the files follow them.
TEST(LatentEditor, SlidersAndKeysDrivenThroughTheInteractor) {
  if (!display_available()) GTEST_SKIP() << "no X display; run the suite under xvfb-run -a";
  testing::ScratchDir dir;
  EditableModel model = linear_phantom_model();
  const auto members = model.region_vertices;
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

// Key d, then press on a vertex of the head, drag, release: the owning region's latents alone are fitted
// (here by the exact least-squares fit of the linear decoder, which can only move vertices along z), the
// vertex reaches the target's z, and the report and the status follow.
TEST(LatentEditor, DragToTargetFitsOnlyTheOwningRegion) {
  if (!display_available()) GTEST_SKIP() << "no X display; run the suite under xvfb-run -a";
  EditableModel model = linear_phantom_model();
  const auto members = model.region_vertices;
  std::vector<int> fitted_latents;
  Eigen::RowVector3d fitted_target = Eigen::RowVector3d::Zero();
  model.fit_vertices = [&](const Eigen::VectorXd& z, const std::vector<int>& vertices, const Vertices& targets,
                           const std::vector<int>& latents) {
    fitted_latents = latents;
    fitted_target = targets.row(0);
    const Vertices now = model.generate(z);
    const double dz = targets(0, 2) - now(vertices[0], 2);  // the minimum-norm change of 0.01 (a + 2 b) = dz
    Eigen::VectorXd out = z;
    out[latents[0]] += dz / 0.05;
    out[latents[1]] += 2 * dz / 0.05;
    return out;
  };
  model.mm_per_unit = 10;
  model.unit = "mm";
  EditorOptions options;
  options.width = 800;
  options.height = 600;
  const Eigen::Index latents = 2 * static_cast<Eigen::Index>(members.size());
  LatentEditor editor(model, Eigen::VectorXd::Zero(latents), options);
  vtkRenderWindowInteractor* interactor = editor.interactor();

  // A vertex the camera sees: the one picked at the display position of a region's vertex.
  int vertex = -1;
  Eigen::Vector3d at;
  for (const auto& region : members) {
    for (size_t k = 0; k < region.size() && vertex < 0; k += 7) {
      at = editor.display_position(region[k]);
      const int picked = editor.pick_vertex(static_cast<int>(std::lround(at[0])), static_cast<int>(std::lround(at[1])));
      if (picked >= 0 && (editor.vertices().row(picked) - editor.vertices().row(region[k])).norm() < 0.02) vertex = picked;
    }
    if (vertex >= 0) break;
  }
  ASSERT_GE(vertex, 0) << "no vertex could be picked";
  at = editor.display_position(vertex);
  const int x = static_cast<int>(std::lround(at[0])), y = static_cast<int>(std::lround(at[1]));

  press(interactor, 'd');
  ASSERT_TRUE(editor.drag_mode());
  interactor->SetEventInformation(x, y, 0, 0);
  interactor->InvokeEvent(vtkCommand::MouseMoveEvent);
  interactor->InvokeEvent(vtkCommand::LeftButtonPressEvent);
  interactor->SetEventInformation(x + 30, y + 25, 0, 0);
  interactor->InvokeEvent(vtkCommand::MouseMoveEvent);
  EXPECT_EQ(editor.code().cwiseAbs().maxCoeff(), 0.0) << "moving the cursor fits nothing before the release";
  interactor->InvokeEvent(vtkCommand::LeftButtonReleaseEvent);

  const DragReport& r = editor.last_drag();
  int owner = -1;
  for (size_t w = 0; w < members.size() && owner < 0; ++w)
    if (std::find(members[w].begin(), members[w].end(), r.vertex) != members[w].end()) owner = static_cast<int>(w);
  ASSERT_GE(owner, 0);
  EXPECT_EQ(r.region, owner);
  EXPECT_EQ(editor.selected_region(), owner);
  EXPECT_EQ(fitted_latents, (std::vector<int>{2 * owner, 2 * owner + 1}));
  for (Eigen::Index j = 0; j < latents; ++j)
    if (j / 2 != owner) {
      EXPECT_EQ(editor.code()[j], 0.0) << j;
    }
  EXPECT_GT(r.distance_before, 0.0);
  EXPECT_LT(r.distance_after, r.distance_before);
  EXPECT_DOUBLE_EQ(editor.latent_slider(0)->GetValue(), editor.code()[2 * owner]);
  // The vertex now has the target's z; what is left is the target's offset in x and y, in mm (x 10).
  const Eigen::RowVector3d offset = fitted_target - editor.starting_vertices().row(r.vertex);
  EXPECT_NEAR(r.distance_before, 10 * offset.norm(), 1e-9);
  EXPECT_NEAR(r.distance_after, 10 * offset.head<2>().norm(), 1e-9);
  EXPECT_GT(std::abs(offset[2]), 1e-4) << "the drag target should leave the vertex's z";
  const Eigen::VectorXd displacement = (editor.vertices() - editor.starting_vertices()).rowwise().norm();
  for (size_t w = 0; w < members.size(); ++w) {
    if (static_cast<int>(w) == owner) continue;
    for (int i : members[w]) EXPECT_EQ(displacement[i], 0.0);
  }
}

TEST(LatentEditor, WithoutADisplayTheCliSaysSoInOneLine) {
  const testing::CommandResult r = testing::run_ledvae("edit --model nowhere", "env -u DISPLAY");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("cannot open an X display"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

}  // namespace
}  // namespace ledvae
