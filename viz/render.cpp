#include "viz/render.h"

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkLightKit.h>
#include <vtkLookupTable.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkTextProperty.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedCharArray.h>

#include <cmath>

#include "analysis/errors.h"
#include "analysis/normals.h"
#include "viz/display.h"
#include "viz/window_png.h"

namespace ledvae {

CameraPreset parse_camera_preset(const std::string& name) {
  if (name == "front") return CameraPreset::Front;
  if (name == "left") return CameraPreset::Left;
  if (name == "right") return CameraPreset::Right;
  if (name == "three-quarter") return CameraPreset::ThreeQuarter;
  throw UsageError("--camera '" + name + "': expected front, left, right or three-quarter");
}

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

void render_mesh_png(const Mesh& input, const std::filesystem::path& png, const RenderOptions& options) {
  const DisplayConnection display;  // outlives the window below
  Mesh coloured;
  double field_lo = 0, field_hi = 1;
  if (options.field) {
    if (options.field->values.size() != input.V.rows())
      throw InputError("render: the scalar field has " + std::to_string(options.field->values.size()) + " values for " +
                       std::to_string(input.V.rows()) + " vertices");
    coloured = input;
    coloured.C = field_colours(*options.field, &field_lo, &field_hi);
  }
  const Mesh& mesh = options.field ? coloured : input;
  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(mesh.V.rows());
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) points->SetPoint(i, mesh.V(i, 0), mesh.V(i, 1), mesh.V(i, 2));
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const vtkIdType ids[3] = {mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2)};
    polys->InsertNextCell(3, ids);
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(polys);
  const Vertices normals = vertex_normals(mesh.V, mesh.F);
  auto normal_array = vtkSmartPointer<vtkDoubleArray>::New();
  normal_array->SetNumberOfComponents(3);
  normal_array->SetNumberOfTuples(mesh.V.rows());
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) normal_array->SetTuple3(i, normals(i, 0), normals(i, 1), normals(i, 2));
  poly->GetPointData()->SetNormals(normal_array);
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly);
  if (mesh.has_colours()) {
    auto colours = vtkSmartPointer<vtkUnsignedCharArray>::New();
    colours->SetNumberOfComponents(3);
    colours->SetNumberOfTuples(mesh.V.rows());
    for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) colours->SetTuple3(i, mesh.C(i, 0), mesh.C(i, 1), mesh.C(i, 2));
    poly->GetPointData()->SetScalars(colours);
    mapper->SetColorModeToDirectScalars();
    mapper->ScalarVisibilityOn();
  } else {
    mapper->ScalarVisibilityOff();
  }
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetInterpolationToPhong();
  actor->GetProperty()->SetSpecular(0.15);
  if (!options.lighting) {
    actor->GetProperty()->SetAmbient(1.0);
    actor->GetProperty()->SetDiffuse(0.0);
    actor->GetProperty()->SetSpecular(0.0);
  }
  auto renderer = vtkSmartPointer<vtkRenderer>::New();
  renderer->AddActor(actor);
  if (options.field) {
    auto table = vtkSmartPointer<vtkLookupTable>::New();
    table->SetNumberOfTableValues(256);
    table->SetRange(field_lo, field_hi);
    for (int k = 0; k < 256; ++k) {
      const Rgb rgb = map_colour(options.field->map, k / 255.0);
      table->SetTableValue(k, rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0, 1.0);
    }
    table->Build();
    auto bar = vtkSmartPointer<vtkScalarBarActor>::New();
    bar->SetLookupTable(table);
    bar->SetTitle(options.field->title.c_str());
    bar->SetNumberOfLabels(5);
    bar->SetPosition(0.86, 0.1);
    bar->SetWidth(0.12);
    bar->SetHeight(0.8);
    bar->SetLabelFormat("%.3g");
    for (vtkTextProperty* text : {bar->GetTitleTextProperty(), bar->GetLabelTextProperty()}) {
      text->SetColor(0.1, 0.1, 0.1);
      text->ShadowOff();
      text->ItalicOff();
    }
    renderer->AddActor2D(bar);
  }
  renderer->SetBackground(1, 1, 1);
  renderer->AutomaticLightCreationOff();
  auto lights = vtkSmartPointer<vtkLightKit>::New();
  lights->AddLightsToRenderer(renderer);
  const Eigen::RowVector3d lo = mesh.V.colwise().minCoeff(), hi = mesh.V.colwise().maxCoeff();
  const Eigen::RowVector3d centre = (lo + hi) / 2;
  const double radius = (hi - lo).norm() / 2;
  Eigen::RowVector3d direction(0, 0, 1);
  switch (options.camera) {
    case CameraPreset::Front: break;
    case CameraPreset::Left: direction << 1, 0, 0; break;
    case CameraPreset::Right: direction << -1, 0, 0; break;
    case CameraPreset::ThreeQuarter: direction << std::sin(0.6), 0.15, std::cos(0.6); break;
  }
  direction.normalize();
  vtkCamera* camera = renderer->GetActiveCamera();
  camera->SetFocalPoint(centre[0], centre[1], centre[2]);
  const Eigen::RowVector3d eye = centre + direction * radius * 3.6;
  camera->SetPosition(eye[0], eye[1], eye[2]);
  camera->SetViewUp(0, 1, 0);
  camera->SetViewAngle(30);
  renderer->ResetCameraClippingRange();
  auto window = vtkSmartPointer<vtkRenderWindow>::New();
  window->SetDisplayId(display.handle());
  window->SetOffScreenRendering(1);
  window->AddRenderer(renderer);
  window->SetSize(options.width, options.height);
  window->SetMultiSamples(0);
  window->Render();
  write_window_png(window, png);
}

}  // namespace ledvae
