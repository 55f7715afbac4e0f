// One mesh on a VTK renderer (white background, three-point light kit, optional scalar bar): the scene
// shared by offscreen renders, grids and the interactive editor. Positions and colours can be replaced
// in place (same topology); the camera is placed from the mesh bounds (y up, z towards the face).
#pragma once
#include <vtkSmartPointer.h>

#include <optional>
#include <string>

#include "analysis/geometry/mesh.h"
#include "viz/render.h"

class vtkActor;
class vtkPolyData;
class vtkRenderer;
class vtkScalarBarActor;

namespace ledvae {

class MeshScene {
 public:
  // The mesh's colours (RGBA per vertex) when it has them, else a plain grey surface.
  MeshScene(const Mesh& mesh, bool lighting = true);
  vtkRenderer* renderer() const { return renderer_; }
  void set_positions(const Vertices& V);  // recomputes normals
  void set_colours(const Colours& C);     // empty: plain grey
  void set_field(const ScalarField& field);  // colours through the map and a scalar bar
  void clear_field();                         // hides the scalar bar (colours stay until set_colours)
  void set_text_size(int pixels);             // scalar bar title and labels
  void compact_scalar_bar();                  // two significant digits, further left: for small grid cells
  // Another mesh's edges drawn over this one (e.g. a registered template over its scan), RGB 0..1.
  void add_wireframe(const Mesh& overlay, double red, double green, double blue);
  // From the bounds of `framing` (default: the current positions), so that several scenes can share a view.
  void place_camera(CameraPreset preset, const Vertices* framing = nullptr);

 private:
  Mesh mesh_;
  vtkSmartPointer<vtkPolyData> poly_;
  vtkSmartPointer<vtkActor> actor_;
  vtkSmartPointer<vtkRenderer> renderer_;
  vtkSmartPointer<vtkScalarBarActor> bar_;
};

}  // namespace ledvae
