#include "viz/render.h"

#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "analysis/core/enum_names.h"
#include "analysis/core/errors.h"
#include "analysis/io/csv.h"
#include "analysis/io/mesh_io.h"
#include "viz/display.h"
#include "viz/mesh_scene.h"
#include "viz/window_png.h"

namespace ledvae {

constexpr EnumName<CameraPreset> kCameraNames[] = {
    {CameraPreset::Front, "front"}, {CameraPreset::Left, "left"}, {CameraPreset::Right, "right"}, {CameraPreset::ThreeQuarter, "three-quarter"}};

CameraPreset parse_camera_preset(const std::string& name) { return parse_enum(kCameraNames, name, "--camera"); }

Colours field_colours(const ScalarField& field, double* lo_out, double* hi_out) {
  double max = field.max;
  if (!(max > 0)) {
    max = 0;
    for (Eigen::Index i = 0; i < field.values.size(); ++i)
      if (std::isfinite(field.values[i])) max = std::max(max, field.map == ColourMap::Diverging ? std::fabs(field.values[i]) : field.values[i]);
    if (!(max > 0)) max = 1;
  }
  const double lo = field.map == ColourMap::Diverging ? -max : 0.0, hi = max;
  Colours c(field.values.size(), 4);
  for (Eigen::Index i = 0; i < field.values.size(); ++i) {
    const double v = field.values[i];
    const Rgb rgb = std::isfinite(v) ? map_colour(field.map, (v - lo) / (hi - lo)) : Rgb{150, 150, 150};
    c.row(i) << rgb[0], rgb[1], rgb[2], 255;
  }
  if (lo_out) *lo_out = lo;
  if (hi_out) *hi_out = hi;
  return c;
}

namespace {

vtkSmartPointer<vtkRenderWindow> offscreen_window(const DisplayConnection& display, int width, int height) {
  auto window = vtkSmartPointer<vtkRenderWindow>::New();
  window->SetDisplayId(display.handle());
  window->SetOffScreenRendering(1);
  window->SetSize(width, height);
  window->SetMultiSamples(0);
  return window;
}

vtkSmartPointer<vtkTextActor> label(const std::string& text, int font_size, double x, double y, bool bold) {
  auto actor = vtkSmartPointer<vtkTextActor>::New();
  actor->SetInput(text.c_str());
  vtkTextProperty* p = actor->GetTextProperty();
  p->SetFontSize(font_size);
  p->SetColor(0.1, 0.1, 0.1);
  p->SetBold(bold);
  p->ShadowOff();
  p->SetJustificationToCentered();
  p->SetVerticalJustificationToCentered();
  actor->SetDisplayPosition(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y)));
  return actor;
}

}  // namespace

namespace {

// Renders the mesh as render_mesh_png does and hands the rendered window to `use`.
template <class Use>
void render_mesh_window(const Mesh& mesh, const RenderOptions& options, Use&& use) {
  const DisplayConnection display;  // outlives the window below
  MeshScene scene(mesh, options.lighting);
  if (options.field) scene.set_field(*options.field);
  if (options.wireframe) scene.add_wireframe(*options.wireframe, 0.85, 0.1, 0.1);
  scene.set_text_size(std::max(12, options.height / 40));
  scene.place_camera(options.camera);
  auto window = offscreen_window(display, options.width, options.height);
  window->AddRenderer(scene.renderer());
  window->Render();
  use(window.GetPointer());
}

}  // namespace

void check_render_size(const RenderOptions& options) {
  if (options.width < 16 || options.height < 16 || options.width > 8192 || options.height > 8192)
    throw UsageError("render width and height must be between 16 and 8192 pixels (got " + std::to_string(options.width) + " x " +
                     std::to_string(options.height) + ")");
}

ScalarField read_vertex_field(const std::string& spec, int vertex_count) {
  const size_t colon = spec.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == spec.size())
    throw UsageError("--field '" + spec + "': expected FILE.csv:COLUMN");
  const CsvTable table = read_csv(spec.substr(0, colon));
  const int column = table.column(spec.substr(colon + 1));
  if (static_cast<int>(table.rows.size()) != vertex_count)
    throw InputError(table.file + ": " + std::to_string(table.rows.size()) + " rows for a mesh of " + std::to_string(vertex_count) +
                     " vertices (one row per vertex expected)");
  ScalarField field;
  field.values.resize(vertex_count);
  for (size_t i = 0; i < table.rows.size(); ++i) {
    const std::string& cell = table.rows[i][static_cast<size_t>(column)];
    field.values[static_cast<Eigen::Index>(i)] = cell == "NA" ? std::nan("") : table.number(i, column);
  }
  field.title = spec.substr(colon + 1);
  return field;
}

Mesh read_mesh_with_faces_from(const std::filesystem::path& file, const std::filesystem::path& faces_from) {
  Mesh mesh = read_mesh(file);
  if (!faces_from.empty()) {
    const Mesh t = read_mesh(faces_from);
    if (t.vertex_count() != mesh.vertex_count())
      throw InputError(file.string() + ": has " + std::to_string(mesh.vertex_count()) + " vertices, the template has " +
                       std::to_string(t.vertex_count()));
    mesh.F = t.F;
    if (!mesh.has_colours()) mesh.C = t.C;
  }
  if (mesh.face_count() == 0) throw InputError(file.string() + ": has no faces (give --faces-from TEMPLATE)");
  return mesh;
}

void render_mesh_png(const Mesh& mesh, const std::filesystem::path& png, const RenderOptions& options) {
  check_render_size(options);
  render_mesh_window(mesh, options, [&](vtkRenderWindow* window) { write_window_png(window, png); });
}

RgbImage render_mesh_image(const Mesh& mesh, const RenderOptions& options) {
  check_render_size(options);
  RgbImage image;
  render_mesh_window(mesh, options, [&](vtkRenderWindow* window) { image = grab_window(window); });
  return image;
}

GridLayout grid_layout(const GridOptions& options, int rows, int columns) {
  GridLayout g;
  g.label_width = options.row_labels.empty() ? 0 : 150;
  g.header_height = options.column_labels.empty() ? 0 : 34;
  g.title_height = options.title.empty() ? 0 : 40;
  g.width = g.label_width + columns * options.cell_width;
  g.height = g.title_height + g.header_height + rows * options.cell_height;
  return g;
}

void render_grid_png(const Mesh& framing, const std::vector<std::vector<GridCell>>& cells, const std::filesystem::path& png,
                     const GridOptions& options) {
  const int rows = static_cast<int>(cells.size());
  int columns = 0;
  for (const auto& row : cells) columns = std::max(columns, static_cast<int>(row.size()));
  if (rows == 0 || columns == 0) throw InputError(png.string() + ": a grid of renders needs at least one cell");
  if (!options.row_labels.empty() && static_cast<int>(options.row_labels.size()) != rows)
    throw InputError(png.string() + ": " + std::to_string(options.row_labels.size()) + " row labels for " + std::to_string(rows) + " rows");
  if (!options.column_labels.empty() && static_cast<int>(options.column_labels.size()) != columns)
    throw InputError(png.string() + ": " + std::to_string(options.column_labels.size()) + " column labels for " +
                     std::to_string(columns) + " columns");
  const GridLayout g = grid_layout(options, rows, columns);
  const DisplayConnection display;
  auto window = offscreen_window(display, g.width, g.height);
  auto background = vtkSmartPointer<vtkRenderer>::New();  // full window, under the cells: the labels
  background->SetBackground(1, 1, 1);
  window->AddRenderer(background);
  if (!options.title.empty()) background->AddActor2D(label(options.title, 20, g.width / 2.0, g.height - g.title_height / 2.0, true));
  for (int c = 0; c < static_cast<int>(options.column_labels.size()); ++c)
    background->AddActor2D(label(options.column_labels[static_cast<size_t>(c)], 16, g.label_width + (c + 0.5) * options.cell_width,
                                 g.height - g.title_height - g.header_height / 2.0, false));
  for (int r = 0; r < static_cast<int>(options.row_labels.size()); ++r)
    background->AddActor2D(label(options.row_labels[static_cast<size_t>(r)], 15, g.label_width / 2.0,
                                 (rows - r - 0.5) * options.cell_height, false));
  std::vector<std::unique_ptr<MeshScene>> scenes;  // alive until the window has rendered
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < static_cast<int>(cells[static_cast<size_t>(r)].size()); ++c) {
      const GridCell& cell = cells[static_cast<size_t>(r)][static_cast<size_t>(c)];
      if (cell.V.rows() != framing.V.rows())
        throw InputError(png.string() + ": cell " + std::to_string(r) + "," + std::to_string(c) + " has " + std::to_string(cell.V.rows()) +
                         " positions for a mesh of " + std::to_string(framing.V.rows()) + " vertices");
      Mesh shown = framing;  // the cell's positions and colours on the grid's topology
      shown.V = cell.V;
      shown.C = cell.field ? Colours() : cell.C;
      auto scene = std::make_unique<MeshScene>(shown, options.lighting);
      scene->place_camera(options.camera, &framing.V);
      if (cell.field) scene->set_field(*cell.field);
      scene->set_text_size(std::max(10, options.cell_height / 20));
      scene->compact_scalar_bar();
      const double x0 = static_cast<double>(g.label_width + c * options.cell_width) / g.width;
      const double y0 = static_cast<double>((rows - r - 1) * options.cell_height) / g.height;
      scene->renderer()->SetViewport(x0, y0, x0 + static_cast<double>(options.cell_width) / g.width,
                                     y0 + static_cast<double>(options.cell_height) / g.height);
      if (!cell.caption.empty()) {  // display coordinates are the window's, not the cell's
        const int size = std::max(10, options.cell_height / 18);
        scene->renderer()->AddActor2D(label(cell.caption, size, g.label_width + (c + 0.5) * options.cell_width,
                                            (rows - r) * options.cell_height - size, false));
      }
      window->AddRenderer(scene->renderer());
      scenes.push_back(std::move(scene));
    }
  window->Render();
  write_window_png(window, png);
}

}  // namespace ledvae
