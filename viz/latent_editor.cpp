#include "viz/latent_editor.h"

#include <vtkActor.h>
#include <vtkCallbackCommand.h>
#include <vtkCellArray.h>
#include <vtkCellPicker.h>
#include <vtkCommand.h>
#include <vtkCoordinate.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkObjectFactory.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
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
#include "analysis/shape/regions.h"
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
  // Mouse hooks (display pixel): true when the editor took the event, so the camera does not move.
  std::function<bool(int, int)> on_press, on_move, on_release;
  void OnChar() override {
    const char key = this->Interactor->GetKeyCode();
    if (on_key && on_key(key)) return;
    if (key == 'q' || key == 'e' || key == 27) this->Interactor->ExitCallback();
  }
  void OnLeftButtonDown() override {
    if (!taken(on_press)) vtkInteractorStyleTrackballCamera::OnLeftButtonDown();
  }
  void OnMouseMove() override {
    if (!taken(on_move)) vtkInteractorStyleTrackballCamera::OnMouseMove();
  }
  void OnLeftButtonUp() override {
    if (!taken(on_release)) vtkInteractorStyleTrackballCamera::OnLeftButtonUp();
  }

 private:
  bool taken(const std::function<bool(int, int)>& hook) {
    if (!hook) return false;
    const int* p = this->Interactor->GetEventPosition();
    return hook(p[0], p[1]);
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
  vtkSmartPointer<vtkCellPicker> picker;
  vtkSmartPointer<vtkPolyData> drag_line;  // from the dragged vertex to the cursor
  vtkSmartPointer<vtkActor> drag_line_actor;
  double drag_depth = 0;                   // the dragged vertex's display depth: the cursor moves in that plane
  bool syncing = false;  // sliders being set from the code: ignore their events

  Eigen::RowVector3d display_to_world(int x, int y, double depth) const {
    vtkRenderer* r = scene->renderer();
    r->SetDisplayPoint(x, y, depth);
    r->DisplayToWorld();
    const double* w = r->GetWorldPoint();
    const double h = w[3] != 0 ? w[3] : 1.0;
    return {w[0] / h, w[1] / h, w[2] / h};
  }
  void set_drag_line(const Eigen::RowVector3d& from, const Eigen::RowVector3d& to) {
    vtkPoints* p = drag_line->GetPoints();
    p->SetPoint(0, from[0], from[1], from[2]);
    p->SetPoint(1, to[0], to[1], to[2]);
    p->Modified();
    drag_line->Modified();
  }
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
  owner_ = owning_regions(model_.region_vertices, model_.template_mesh.vertex_count());
  impl_->picker = vtkSmartPointer<vtkCellPicker>::New();
  impl_->picker->SetTolerance(0.0005);
  impl_->drag_line = vtkSmartPointer<vtkPolyData>::New();
  {
    auto points = vtkSmartPointer<vtkPoints>::New();
    points->SetNumberOfPoints(2);
    points->SetPoint(0, 0, 0, 0);
    points->SetPoint(1, 0, 0, 0);
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    const vtkIdType ends[2] = {0, 1};
    lines->InsertNextCell(2, ends);
    impl_->drag_line->SetPoints(points);
    impl_->drag_line->SetLines(lines);
  }
  auto line_mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  line_mapper->SetInputData(impl_->drag_line);
  impl_->drag_line_actor = vtkSmartPointer<vtkActor>::New();
  impl_->drag_line_actor->SetMapper(line_mapper);
  impl_->drag_line_actor->GetProperty()->SetColor(0.9, 0.1, 0.1);
  impl_->drag_line_actor->GetProperty()->SetLineWidth(3);
  impl_->drag_line_actor->GetProperty()->LightingOff();
  impl_->drag_line_actor->PickableOff();
  impl_->drag_line_actor->VisibilityOff();
  impl_->scene->renderer()->AddActor(impl_->drag_line_actor);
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
      case 'd':
        if (!model_.fit_vertices) return false;
        toggle_drag_mode();
        return true;
      case 's': std::printf("saved %s\n", save_mesh().string().c_str()); return true;
      case 'p': std::printf("saved %s\n", save_screenshot().string().c_str()); return true;
      case 'n': select_region((region_ + 1) % static_cast<int>(model_.region_names.size())); render(); return true;
      case 'b': select_region((region_ + static_cast<int>(model_.region_names.size()) - 1) % static_cast<int>(model_.region_names.size())); render(); return true;
      default: return false;
    }
  };
  impl_->style->on_press = [this](int x, int y) { return drag_press(x, y); };
  impl_->style->on_move = [this](int x, int y) { return drag_move(x, y); };
  impl_->style->on_release = [this](int x, int y) { return drag_release(x, y); };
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
  std::printf("ledvae edit: drag the sliders; keys: n/b next/previous region, r random code, 0 reset, h heat map,%s s save PLY, "
              "p screenshot, q quit\n", model_.fit_vertices ? " d drag vertices (on/off)," : "");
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
    field.values = (current_ - start_shape_).rowwise().norm() * model_.mm_per_unit;
    field.title = "distance from the start (" + model_.unit + ")";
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
  show_status();
}

void LatentEditor::show_status() {
  std::string text = "n / b   next / previous region\nr   random code    0   reset\nh   heat map";
  if (model_.fit_vertices) text += std::string("\nd   drag vertices: ") + (drag_mode_ ? "on" : "off");
  text += "\ns   save PLY    p   screenshot\nq   quit";
  if (!message_.empty()) text += "\n\n" + message_;
  impl_->status->SetInput(text.c_str());
}

void LatentEditor::toggle_drag_mode() {
  if (!model_.fit_vertices) throw UsageError("edit: this model offers no direct manipulation");
  drag_mode_ = !drag_mode_;
  message_ = drag_mode_ ? "press on a vertex, drag to the target, release" : "";
  show_status();
  render();
}

int LatentEditor::pick_vertex(int x, int y) const {
  vtkRenderer* r = impl_->scene->renderer();
  if (!r->IsInViewport(x, y)) return -1;
  if (!impl_->picker->Pick(x, y, 0, r) || impl_->picker->GetCellId() < 0) return -1;
  const vtkIdType v = impl_->picker->GetPointId();
  return v >= 0 && v < current_.rows() ? static_cast<int>(v) : -1;
}

Eigen::Vector3d LatentEditor::display_position(int vertex) const {
  if (vertex < 0 || vertex >= current_.rows()) throw UsageError("edit: vertex " + std::to_string(vertex) + " does not exist");
  vtkRenderer* r = impl_->scene->renderer();
  r->SetWorldPoint(current_(vertex, 0), current_(vertex, 1), current_(vertex, 2), 1.0);
  r->WorldToDisplay();
  const double* d = r->GetDisplayPoint();
  return {d[0], d[1], d[2]};
}

DragReport LatentEditor::drag_vertex(int vertex, const Eigen::RowVector3d& target) {
  if (!model_.fit_vertices) throw UsageError("edit: this model offers no direct manipulation");
  if (vertex < 0 || vertex >= current_.rows())
    throw UsageError("edit: vertex " + std::to_string(vertex) + " does not exist (0.." + std::to_string(current_.rows() - 1) + ")");
  DragReport report;
  report.vertex = vertex;
  report.region = owner_[static_cast<size_t>(vertex)];
  report.distance_before = report.distance_after = (current_.row(vertex) - target).norm() * model_.mm_per_unit;
  char line[200];
  if (report.region < 0) {
    std::snprintf(line, sizeof line, "vertex %d belongs to no region: nothing fitted", vertex);
  } else {
    std::vector<int> latents;
    for (int k = 0; k < model_.kappa; ++k) latents.push_back(report.region * model_.kappa + k);
    code_ = model_.fit_vertices(code_, {vertex}, Vertices(target), latents);
    region_ = report.region;
    update_shape();
    report.distance_after = (current_.row(vertex) - target).norm() * model_.mm_per_unit;
    std::snprintf(line, sizeof line, "vertex %d (%s): %.3g -> %.3g %s from the target", vertex,
                  model_.region_names[static_cast<size_t>(report.region)].c_str(), report.distance_before, report.distance_after,
                  model_.unit.c_str());
  }
  message_ = line;
  last_drag_ = report;
  sync_sliders();
  render();
  return report;
}

bool LatentEditor::drag_press(int x, int y) {
  if (!drag_mode_) return false;
  const int v = pick_vertex(x, y);
  if (v < 0) return false;  // off the head: the camera turns as usual
  dragged_vertex_ = v;
  impl_->drag_depth = display_position(v)[2];
  impl_->set_drag_line(current_.row(v), current_.row(v));
  impl_->drag_line_actor->VisibilityOn();
  render();
  return true;
}

bool LatentEditor::drag_move(int x, int y) {
  if (dragged_vertex_ < 0) return false;
  const Eigen::RowVector3d at = impl_->display_to_world(x, y, impl_->drag_depth);
  impl_->set_drag_line(current_.row(dragged_vertex_), at);
  char line[160];
  std::snprintf(line, sizeof line, "vertex %d: %.3g %s to the cursor", dragged_vertex_,
                (current_.row(dragged_vertex_) - at).norm() * model_.mm_per_unit, model_.unit.c_str());
  message_ = line;
  show_status();
  render();
  return true;
}

bool LatentEditor::drag_release(int x, int y) {
  if (dragged_vertex_ < 0) return false;
  const int v = dragged_vertex_;
  dragged_vertex_ = -1;
  impl_->drag_line_actor->VisibilityOff();
  drag_vertex(v, impl_->display_to_world(x, y, impl_->drag_depth));
  return true;
}

}  // namespace ledvae
