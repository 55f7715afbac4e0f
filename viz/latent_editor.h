// The interactive latent editor: the generated head in a VTK window, a region selector (slider and the
// keys n / b) and kappa sliders (-3..3) for the selected region's latents. Keys: r a random code
// (N(0, t^2), seed advanced per press), 0 back to the starting code, h the displacement heat map against
// the starting shape, s save the mesh (PLY), p save a screenshot (PNG), d direct manipulation (press on
// a vertex, drag, release: the owning region's codes are fitted to the target); q or Escape closes.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "analysis/geometry/mesh.h"

class vtkRenderWindow;
class vtkRenderWindowInteractor;
class vtkSliderRepresentation2D;

namespace ledvae {

// What the editor needs of a trained model (torch-free): the template (faces, region colours), the
// region layout of the code and the decoder.
struct EditableModel {
  Mesh template_mesh;
  std::vector<std::string> region_names;
  std::vector<std::vector<int>> region_vertices;
  int kappa = 0;
  std::function<Vertices(const Eigen::VectorXd&)> generate;
  // Direct manipulation: the code after moving only `latents` so that the decoded `vertices` approach
  // `targets` (one row each, model units). Empty: the editor offers no dragging.
  std::function<Eigen::VectorXd(const Eigen::VectorXd& code, const std::vector<int>& vertices, const Vertices& targets,
                                const std::vector<int>& latents)>
      fit_vertices;
  double mm_per_unit = 1;      // distances shown (heat map, drags) are model units times this
  std::string unit = "units";  // their name: "mm" when the model knows its unit
};

// One drag: the vertex, the region owning it (whose latents alone were fitted; -1: none, nothing
// changed) and the vertex's distance to the target before and after, in the model's `unit`.
struct DragReport {
  int vertex = -1, region = -1;
  double distance_before = 0, distance_after = 0;
};

struct EditorOptions {
  int width = 1000, height = 800;
  double slider_range = 3.0;
  double truncation = 0.8;
  std::uint64_t seed = 1;
  std::filesystem::path save_folder = ".";  // edited_<n>.ply and screenshot_<n>.png go here
};

class LatentEditor {
 public:
  // Opens the window (require_display() first); `start` is the initial code (latent size).
  LatentEditor(EditableModel model, const Eigen::VectorXd& start, const EditorOptions& options = {});
  ~LatentEditor();
  LatentEditor(const LatentEditor&) = delete;
  LatentEditor& operator=(const LatentEditor&) = delete;

  void run();  // the interactive loop, until the window is closed

  // For scripts and tests (the sliders and keys call the same functions).
  void select_region(int region);
  void set_latent(int k, double value);  // k-th latent (0-based) of the selected region
  void random_code();
  void reset();
  void toggle_heat_map();
  void toggle_drag_mode();  // key d; while on, the left button drags vertices instead of the camera
  // The vertex under display pixel (x, y) (VTK display coordinates, origin bottom left); -1 for none.
  int pick_vertex(int x, int y) const;
  // A vertex's display position: pixel x, y and the depth-buffer z (for pixels at its depth).
  Eigen::Vector3d display_position(int vertex) const;
  // Fits the codes of the region owning `vertex` so that it approaches `target` (model units).
  DragReport drag_vertex(int vertex, const Eigen::RowVector3d& target);
  std::filesystem::path save_mesh();
  std::filesystem::path save_screenshot();
  void render();

  int selected_region() const { return region_; }
  const Eigen::VectorXd& code() const { return code_; }
  const Vertices& vertices() const { return current_; }
  const Vertices& starting_vertices() const { return start_shape_; }
  bool heat_map() const { return heat_map_; }
  bool drag_mode() const { return drag_mode_; }
  const DragReport& last_drag() const { return last_drag_; }
  vtkRenderWindow* window() const;
  vtkRenderWindowInteractor* interactor() const;
  vtkSliderRepresentation2D* latent_slider(int k) const;  // of the selected region
  vtkSliderRepresentation2D* region_slider() const;

 private:
  struct Impl;
  void update_shape();
  void sync_sliders();
  void show_status();
  bool drag_press(int x, int y);
  bool drag_move(int x, int y);
  bool drag_release(int x, int y);
  EditableModel model_;
  EditorOptions options_;
  Eigen::VectorXd start_code_, code_;
  Vertices start_shape_, current_;
  int region_ = 0, saved_meshes_ = 0, saved_screenshots_ = 0;
  std::uint64_t random_draws_ = 0;
  bool heat_map_ = false, drag_mode_ = false;
  int dragged_vertex_ = -1;
  DragReport last_drag_;
  std::vector<int> owner_;  // per vertex: the owning region, -1 for none
  std::string message_;     // the last action's line, under the key help
  std::unique_ptr<Impl> impl_;
};

}  // namespace ledvae
