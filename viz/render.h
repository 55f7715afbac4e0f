// Offscreen VTK rendering of a mesh with its per-vertex RGBA colours (e.g. region colours) to a PNG:
// camera presets from the mesh bounds (y up, z towards the face), three-point lighting.
#pragma once
#include <filesystem>
#include <string>

#include "analysis/mesh.h"

namespace ledvae {

enum class CameraPreset { Front, Left, Right, ThreeQuarter };
CameraPreset parse_camera_preset(const std::string& name);  // front, left, right, three-quarter

struct RenderOptions {
  int width = 800, height = 800;
  CameraPreset camera = CameraPreset::ThreeQuarter;
  bool lighting = true;  // false: flat, unlit colours (exact palette colours in the image)
};

// Writes the PNG atomically; requires a display (require_display()).
void render_mesh_png(const Mesh& mesh, const std::filesystem::path& png, const RenderOptions& options = {});

}  // namespace ledvae
