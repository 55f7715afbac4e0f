#include "viz/latent_editor.h"

#include <vtkCallbackCommand.h>
#include <vtkCommand.h>
#include <vtkCoordinate.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkObjectFactory.h>
#include <vtkProperty2D.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkSliderRepresentation2D.h>
#include <vtkSliderWidget.h>
#include <vtkSmartPointer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>

#include <cmath>
#include <cstdio>

#include "analysis/core/errors.h"
#include "analysis/io/mesh_io.h"
#include "analysis/core/random.h"
#include "viz/display.h"
#include "viz/mesh_scene.h"
#include "viz/window_png.h"

namespace ledvae {

namespace {

// Trackball camera on the mouse; the editor's keys instead of VTK's defaults (which would switch to
// wireframe, pick, stereo ...); q, e and Escape close the window.
class EditorStyle : public vtkInteractorStyleTrackballCamera {
 public:
  static EditorStyle* New();
  vtkTypeMacro(EditorStyle, vtkInteractorStyleTrackballCamera);
  std::function<bool(char)> on_key;
  void OnChar() override {
    const char key = this->Interactor->GetKeyCode();
    if (on_key && on_key(key)) return;
    if (key == 'q' || key == 'e' || key == 27) this->Interactor->ExitCallback();
  }
};
vtkStandardNewMacro(EditorStyle);

vtkSmartPointer<vtkSliderRepresentation2D> slider(double y, double lo, double hi, const std::string& title) {
  auto rep = vtkSmartPointer<vtkSliderRepresentation2D>::New();
  rep->SetMinimumValue(lo);
  rep->SetMaximumValue(hi);
  rep->SetValue(0);
  rep->SetTitleText(title.c_str());
  rep->GetPoint1Coordinate()->SetCoordinateSystemToNormalizedDisplay();
  rep->GetPoint1Coordinate()->SetValue(0.03, y);
  rep->GetPoint2Coordinate()->SetCoordinateSystemToNormalizedDisplay();
  rep->GetPoint2Coordinate()->SetValue(0.27, y);
  rep->SetSliderLength(0.03);
  rep->SetSliderWidth(0.03);
  rep->SetTubeWidth(0.008);
  rep->SetEndCapLength(0.01);
  rep->SetTitleHeight(0.025);
  rep->SetLabelHeight(0.022);
  rep->GetTitleProperty()->SetColor(0.1, 0.1, 0.1);
  rep->GetTitleProperty()->ShadowOff();
  rep->GetTitleProperty()->BoldOff();
  rep->GetLabelProperty()->SetColor(0.1, 0.1, 0.1);
  rep->GetLabelProperty()->ShadowOff();
  rep->GetTubeProperty()->SetColor(0.6, 0.6, 0.6);
  rep->GetSliderProperty()->SetColor(0.85, 0.3, 0.2);
  rep->GetCapProperty()->SetColor(0.4, 0.4, 0.4);
  rep->GetSelectedProperty()->SetColor(0.95, 0.5, 0.1);
  return rep;
}

}  // namespace

struct LatentEditor::Impl {
  DisplayConnection display;
  std::unique_ptr<MeshScene> scene;
  vtkSmartPointer<vtkRenderer> controls;
  vtkSmartPointer<vtkRenderWindow> window;
  vtkSmartPointer<vtkRenderWindowInteractor> interactor;
  vtkSmartPointer<EditorStyle> style;
  vtkSmartPointer<vtkSliderWidget> region_widget;
  std::vector<vtkSmartPointer<vtkSliderWidget>> latent_widgets;
  std::vector<vtkSmartPointer<vtkCallbackCommand>> callbacks;
  vtkSmartPointer<vtkTextActor> status;
  bool syncing = false;  // sliders being set from the code: ignore their events
};

LatentEditor::LatentEditor(EditableModel model, const Eigen::VectorXd& start, const EditorOptions& options)
    : model_(std::move(model)), options_(options), start_code_(start), code_(start) {
  const int regions = static_cast<int>(model_.region_names.size());
  if (model_.kappa < 1 || regions < 1 || start.size() != regions * model_.kappa)
    throw InputError("edit: a code of " + std::to_string(start.size()) + " values for " + std::to_string(regions) + " regions of " +
                     std::to_string(model_.kappa) + " latents");
  if (!model_.generate) throw InputError("edit: the model has no decoder");
  impl_ = std::make_unique<Impl>();
  start_shape_ = model_.generate(start_code_);
  current_ = start_shape_;
  Mesh shown = model_.template_mesh;
  shown.V = start_shape_;
  impl_->scene = std::make_unique<MeshScene>(shown);
  impl_->scene->place_camera(CameraPreset::ThreeQuarter);
  impl_->scene->set_text_size(14);
  impl_->scene->renderer()->SetViewport(0.3, 0, 1, 1);
  impl_->controls = vtkSmartPointer<vtkRenderer>::New();
  impl_->controls->SetViewport(0, 0, 0.3, 1);
  impl_->controls->SetBackground(0.94, 0.94, 0.94);
  impl_->status = vtkSmartPointer<vtkTextActor>::New();
  impl_->status->GetTextProperty()->SetFontSize(14);
  impl_->status->GetTextProperty()->SetColor(0.1, 0.1, 0.1);
  impl_->status->GetTextProperty()->ShadowOff();
  impl_->status->SetDisplayPosition(12, 12);
  impl_->controls->AddActor2D(impl_->status);
  impl_->window = vtkSmartPointer<vtkRenderWindow>::New();
  impl_->window->SetDisplayId(impl_->display.handle());
  impl_->window->SetSize(options_.width, options_.height);
  impl_->window->SetMultiSamples(0);
  impl_->window->SetWindowName("ledvae edit");
  impl_->window->AddRenderer(impl_->controls);
  impl_->window->AddRenderer(impl_->scene->renderer());
  impl_->interactor = vtkSmartPointer<vtkRenderWindowInteractor>::New();
  impl_->interactor->SetRenderWindow(impl_->window);
  impl_->style = vtkSmartPointer<EditorStyle>::New();
  impl_->style->SetDefaultRenderer(impl_->scene->renderer());
  impl_->style->on_key = [this](char key) {
    switch (key) {
      case 'r': random_code(); return true;
      case '0': reset(); return true;
      case 'h': toggle_heat_map(); return true;
      case 's': std::printf("saved %s\n", save_mesh().string().c_str()); return true;
      case 'p': std::printf("saved %s\n", save_screenshot().string().c_str()); return true;
      case 'n': select_region((region_ + 1) % static_cast<int>(model_.region_names.size())); render(); return true;
      case 'b': select_region((region_ + static_cast<int>(model_.region_names.size()) - 1) % static_cast<int>(model_.region_names.size())); render(); return true;
      default: return false;
    }
  };
  impl_->interactor->SetInteractorStyle(impl_->style);
  impl_->interactor->Initialize();

  auto add_widget = [this](vtkSmartPointer<vtkSliderRepresentation2D> rep, std::function<void(double, bool)> changed) {
    auto widget = vtkSmartPointer<vtkSliderWidget>::New();
    widget->SetInteractor(impl_->interactor);
    widget->SetCurrentRenderer(impl_->controls);
    widget->SetRepresentation(rep);
    widget->SetAnimationModeToJump();
    auto callback = vtkSmartPointer<vtkCallbackCommand>::New();
    auto* handler = new std::function<void(double, bool)>(std::move(changed));
    callback->SetClientData(handler);
    callback->SetClientDataDeleteCallback([](void* p) { delete static_cast<std::function<void(double, bool)>*>(p); });
    callback->SetCallback([](vtkObject* caller, unsigned long event, void* data, void*) {
      auto* w = static_cast<vtkSliderWidget*>(caller);
      const double value = static_cast<vtkSliderRepresentation2D*>(w->GetRepresentation())->GetValue();
      (*static_cast<std::function<void(double, bool)>*>(data))(value, event == vtkCommand::EndInteractionEvent);
    });
    widget->AddObserver(vtkCommand::InteractionEvent, callback);
    widget->AddObserver(vtkCommand::EndInteractionEvent, callback);
    widget->EnabledOn();
    impl_->callbacks.push_back(callback);
    return widget;
  };
  impl_->region_widget = add_widget(slider(0.92, 1, regions, "region"), [this](double value, bool end) {
    if (impl_->syncing) return;
    const int r = static_cast<int>(std::lround(value)) - 1;
    if (r != region_) select_region(r);
    if (end) sync_sliders();  // snap to the integer
    render();
  });
  for (int k = 0; k < model_.kappa; ++k) {
    impl_->latent_widgets.push_back(add_widget(slider(0.8 - 0.11 * k, -options_.slider_range, options_.slider_range, ""), [this, k](double value, bool) {
      if (impl_->syncing) return;
      set_latent(k, value);
      render();
    }));
  }
  select_region(0);
  render();
}

LatentEditor::~LatentEditor() {
  if (impl_) {
    for (auto& w : impl_->latent_widgets) w->EnabledOff();
    impl_->region_widget->EnabledOff();
    impl_->window->Finalize();
  }
}

void LatentEditor::run() {
  std::printf("ledvae edit: drag the sliders; keys: n/b next/previous region, r random code, 0 reset, h heat map, s save PLY, "
              "p screenshot, q quit\n");
  std::fflush(stdout);
  impl_->interactor->Start();
}

void LatentEditor::select_region(int region) {
  if (region < 0 || region >= static_cast<int>(model_.region_names.size()))
    throw UsageError("edit: region " + std::to_string(region + 1) + " does not exist (1.." + std::to_string(model_.region_names.size()) + ")");
  region_ = region;
  sync_sliders();
}

void LatentEditor::set_latent(int k, double value) {
  if (k < 0 || k >= model_.kappa) throw UsageError("edit: latent " + std::to_string(k + 1) + " of " + std::to_string(model_.kappa));
  code_[region_ * model_.kappa + k] = value;
  update_shape();
}

void LatentEditor::random_code() {
  Rng rng = Rng::stream(options_.seed, random_draws_++);
  for (Eigen::Index j = 0; j < code_.size(); ++j) code_[j] = options_.truncation * rng.normal();
  sync_sliders();
  update_shape();
  render();
}

void LatentEditor::reset() {
  code_ = start_code_;
  sync_sliders();
  update_shape();
  render();
}

void LatentEditor::toggle_heat_map() {
  heat_map_ = !heat_map_;
  if (!heat_map_) {  // back to the region colours; update_shape() recolours only while the map is on
    impl_->scene->clear_field();
    impl_->scene->set_colours(model_.template_mesh.C);
  }
  update_shape();
  render();
}

std::filesystem::path LatentEditor::save_mesh() {
  char name[32];
  std::snprintf(name, sizeof name, "edited_%03d.ply", ++saved_meshes_);
  const std::filesystem::path path = options_.save_folder / name;
  Mesh mesh = model_.template_mesh;
  mesh.V = current_;
  write_ply(path, mesh);
  return path;
}

std::filesystem::path LatentEditor::save_screenshot() {
  char name[32];
  std::snprintf(name, sizeof name, "screenshot_%03d.png", ++saved_screenshots_);
  const std::filesystem::path path = options_.save_folder / name;
  render();
  write_window_png(impl_->window, path);
  return path;
}

void LatentEditor::render() { impl_->window->Render(); }

vtkRenderWindow* LatentEditor::window() const { return impl_->window; }
vtkRenderWindowInteractor* LatentEditor::interactor() const { return impl_->interactor; }
vtkSliderRepresentation2D* LatentEditor::latent_slider(int k) const {
  return static_cast<vtkSliderRepresentation2D*>(impl_->latent_widgets.at(static_cast<size_t>(k))->GetRepresentation());
}
vtkSliderRepresentation2D* LatentEditor::region_slider() const {
  return static_cast<vtkSliderRepresentation2D*>(impl_->region_widget->GetRepresentation());
}

void LatentEditor::update_shape() {
  current_ = model_.generate(code_);
  impl_->scene->set_positions(current_);
  if (heat_map_) {
    ScalarField field;
    field.values = (current_ - start_shape_).rowwise().norm();
    field.title = "distance from the start";
    impl_->scene->set_field(field);
  }
}

void LatentEditor::sync_sliders() {
  impl_->syncing = true;
  region_slider()->SetValue(region_ + 1);
  region_slider()->SetTitleText(("region: " + model_.region_names[static_cast<size_t>(region_)]).c_str());
  for (int k = 0; k < model_.kappa; ++k) {
    latent_slider(k)->SetValue(code_[region_ * model_.kappa + k]);
    latent_slider(k)->SetTitleText((model_.region_names[static_cast<size_t>(region_)] + "_" + std::to_string(k + 1)).c_str());
  }
  impl_->syncing = false;
  impl_->status->SetInput("n / b   next / previous region\nr   random code    0   reset\nh   heat map\ns   save PLY    p   screenshot\nq   quit");
}

}  // namespace ledvae
