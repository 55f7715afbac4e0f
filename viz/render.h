// Offscreen VTK rendering of a mesh to a PNG, coloured by its per-vertex RGBA colours (e.g. region
// colours) or by a scalar field through a colour map with a scalar bar; camera presets from the mesh
// bounds (y up, z towards the face), three-point lighting.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "analysis/geometry/mesh.h"
#include "viz/colour_maps.h"

namespace ledvae {

enum class CameraPreset { Front, Left, Right, ThreeQuarter };
CameraPreset parse_camera_preset(const std::string& name);  // front, left, right, three-quarter

// Values per vertex; Sequential maps [0, max] (max <= 0: the largest value), Diverging [-max, max]
// (max <= 0: the largest |value|). NaN vertices are grey.
struct ScalarField {
  Eigen::VectorXd values;
  ColourMap map = ColourMap::Sequential;
  double max = 0;
  std::string title;  // scalar bar title, with units, e.g. "displacement (mm)"
};

struct RenderOptions {
  int width = 800, height = 800;
  CameraPreset camera = CameraPreset::ThreeQuarter;
  bool lighting = true;  // false: flat, unlit colours (exact palette colours in the image)
  std::optional<ScalarField> field;
  std::optional<Mesh> wireframe;  // another mesh's edges drawn over the mesh (red), e.g. a registered template
};

// UsageError unless width and height are between 16 and 8192 pixels; render_mesh_png/image check it.
void check_render_size(const RenderOptions& options);

// FILE.csv:COLUMN, one row per vertex (NA allowed), titled by the column; InputError naming the file
// when its rows are not one per vertex, UsageError for a spec without a column.
ScalarField read_vertex_field(const std::string& spec, int vertex_count);

// The mesh of `file`, with the faces (and, when it has none, the colours) of `faces_from` when that is
// not empty, for vertex-only meshes; InputError when the vertex counts differ or no faces result.
Mesh read_mesh_with_faces_from(const std::filesystem::path& file, const std::filesystem::path& faces_from);

// The per-vertex colours of a field and the value range [lo, hi] the map spans.
Colours field_colours(const ScalarField& field, double* lo = nullptr, double* hi = nullptr);

// Writes the PNG atomically; requires a display (require_display()).
void render_mesh_png(const Mesh& mesh, const std::filesystem::path& png, const RenderOptions& options = {});

// An 8-bit RGB image, rows top to bottom, pixels left to right (height x width x 3 bytes).
struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
};
// The same render as render_mesh_png, in memory.
RgbImage render_mesh_image(const Mesh& mesh, const RenderOptions& options = {});

// A grid of renders of one topology: cells[row][column] give positions and either colours or a field
// (each field cell has its own scalar bar). Row labels on the left, column labels on top, a title above.
struct GridCell {
  Vertices V;
  Colours C;  // empty: grey, unless a field is given
  std::optional<ScalarField> field;
  std::string caption;  // drawn at the top of the cell
};
struct GridOptions {
  int cell_width = 260, cell_height = 260;
  CameraPreset camera = CameraPreset::ThreeQuarter;  // placed once from `framing` for every cell
  bool lighting = true;
  std::string title;
  std::vector<std::string> row_labels, column_labels;
};
// Pixel layout: cells start at x = label_width, below title_height + header_height.
struct GridLayout {
  int width = 0, height = 0, label_width = 0, title_height = 0, header_height = 0;
};
GridLayout grid_layout(const GridOptions& options, int rows, int columns);
// `framing` (the template or the mean shape) fixes the camera so that cells are comparable.
void render_grid_png(const Mesh& framing, const std::vector<std::vector<GridCell>>& cells, const std::filesystem::path& png,
                     const GridOptions& options);

}  // namespace ledvae
