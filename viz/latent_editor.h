// The interactive latent editor: the generated head in a VTK window, a region selector (slider and the
// keys n / b) and kappa sliders (-3..3) for the selected region's latents. Keys: r a random code
// (N(0, t^2), seed advanced per press), 0 back to the starting code, h the displacement heat map against
// the starting shape, s save the mesh (PLY), p save a screenshot (PNG); q or Escape closes.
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
  std::filesystem::path save_mesh();
  std::filesystem::path save_screenshot();
  void render();

  int selected_region() const { return region_; }
  const Eigen::VectorXd& code() const { return code_; }
  const Vertices& vertices() const { return current_; }
  const Vertices& starting_vertices() const { return start_shape_; }
  bool heat_map() const { return heat_map_; }
  vtkRenderWindow* window() const;
  vtkRenderWindowInteractor* interactor() const;
  vtkSliderRepresentation2D* latent_slider(int k) const;  // of the selected region
  vtkSliderRepresentation2D* region_slider() const;

 private:
  struct Impl;
  void update_shape();
  void sync_sliders();
  EditableModel model_;
  EditorOptions options_;
  Eigen::VectorXd start_code_, code_;
  Vertices start_shape_, current_;
  int region_ = 0, saved_meshes_ = 0, saved_screenshots_ = 0;
  std::uint64_t random_draws_ = 0;
  bool heat_map_ = false;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ledvae
