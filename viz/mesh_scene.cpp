#include "viz/mesh_scene.h"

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
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/geometry/normals.h"

namespace ledvae {

namespace {
// A VTK array of 3-tuples, one per row of an N x 3 matrix (positions, normals, colours).
template <class Array, class Matrix>
vtkSmartPointer<Array> rows_as_tuples(const Matrix& M) {
  auto array = vtkSmartPointer<Array>::New();
  array->SetNumberOfComponents(3);
  array->SetNumberOfTuples(M.rows());
  for (Eigen::Index i = 0; i < M.rows(); ++i) array->SetTuple3(i, M(i, 0), M(i, 1), M(i, 2));
  return array;
}
}  // namespace

namespace {
vtkSmartPointer<vtkPolyData> triangles_of(const Mesh& mesh) {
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
  return poly;
}
}  // namespace

MeshScene::MeshScene(const Mesh& mesh, bool lighting) : mesh_(mesh) {
  poly_ = triangles_of(mesh);
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly_);
  actor_ = vtkSmartPointer<vtkActor>::New();
  actor_->SetMapper(mapper);
  actor_->GetProperty()->SetInterpolationToPhong();
  actor_->GetProperty()->SetSpecular(0.15);
  if (!lighting) {  // exact colours in the image
    actor_->GetProperty()->SetAmbient(1.0);
    actor_->GetProperty()->SetDiffuse(0.0);
    actor_->GetProperty()->SetSpecular(0.0);
  }
  renderer_ = vtkSmartPointer<vtkRenderer>::New();
  renderer_->AddActor(actor_);
  renderer_->SetBackground(1, 1, 1);
  renderer_->AutomaticLightCreationOff();
  auto lights = vtkSmartPointer<vtkLightKit>::New();
  lights->AddLightsToRenderer(renderer_);
  bar_ = vtkSmartPointer<vtkScalarBarActor>::New();
  bar_->SetNumberOfLabels(5);
  bar_->SetPosition(0.80, 0.1);
  bar_->SetWidth(0.16);
  bar_->SetHeight(0.8);
  bar_->SetLabelFormat("%.3g");
  for (vtkTextProperty* text : {bar_->GetTitleTextProperty(), bar_->GetLabelTextProperty()}) {
    text->SetColor(0.1, 0.1, 0.1);
    text->ShadowOff();
    text->ItalicOff();
  }
  bar_->SetVisibility(0);
  renderer_->AddActor2D(bar_);
  set_positions(mesh.V);
  set_colours(mesh.C);
}

void MeshScene::set_positions(const Vertices& V) {
  if (V.rows() != mesh_.V.rows())
    throw InputError("render: " + std::to_string(V.rows()) + " positions for a mesh of " + std::to_string(mesh_.V.rows()) + " vertices");
  mesh_.V = V;
  vtkPoints* points = poly_->GetPoints();
  for (Eigen::Index i = 0; i < V.rows(); ++i) points->SetPoint(i, V(i, 0), V(i, 1), V(i, 2));
  points->Modified();
  const Vertices normals = vertex_normals(V, mesh_.F);
  poly_->GetPointData()->SetNormals(rows_as_tuples<vtkDoubleArray>(normals));
  poly_->Modified();
}

void MeshScene::set_colours(const Colours& C) {
  auto* mapper = vtkPolyDataMapper::SafeDownCast(actor_->GetMapper());
  if (C.rows() == 0) {
    poly_->GetPointData()->SetScalars(nullptr);
    mapper->ScalarVisibilityOff();
    actor_->GetProperty()->SetColor(0.82, 0.78, 0.74);
  } else {
    if (C.rows() != mesh_.V.rows())
      throw InputError("render: " + std::to_string(C.rows()) + " colours for a mesh of " + std::to_string(mesh_.V.rows()) + " vertices");
    poly_->GetPointData()->SetScalars(rows_as_tuples<vtkUnsignedCharArray>(C));
    mapper->SetColorModeToDirectScalars();
    mapper->ScalarVisibilityOn();
  }
  poly_->Modified();
}

void MeshScene::set_field(const ScalarField& field) {
  if (field.values.size() != mesh_.V.rows())
    throw InputError("render: the scalar field has " + std::to_string(field.values.size()) + " values for " +
                     std::to_string(mesh_.V.rows()) + " vertices");
  double lo = 0, hi = 1;
  set_colours(field_colours(field, &lo, &hi));
  auto table = vtkSmartPointer<vtkLookupTable>::New();
  table->SetNumberOfTableValues(256);
  table->SetRange(lo, hi);
  for (int k = 0; k < 256; ++k) {
    const Rgb rgb = map_colour(field.map, k / 255.0);
    table->SetTableValue(k, rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0, 1.0);
  }
  table->Build();
  bar_->SetLookupTable(table);
  bar_->SetTitle(field.title.c_str());
  bar_->SetVisibility(1);
}

void MeshScene::clear_field() { bar_->SetVisibility(0); }

void MeshScene::compact_scalar_bar() {
  bar_->SetPosition(0.76, 0.1);
  bar_->SetWidth(0.22);
  bar_->SetLabelFormat("%.2g");
}

void MeshScene::set_text_size(int pixels) {
  bar_->UnconstrainedFontSizeOn();
  bar_->GetTitleTextProperty()->SetFontSize(pixels);
  bar_->GetLabelTextProperty()->SetFontSize(pixels);
}

void MeshScene::place_camera(CameraPreset preset, const Vertices* framing) {
  const Vertices& V = framing ? *framing : mesh_.V;
  const Eigen::RowVector3d lo = V.colwise().minCoeff(), hi = V.colwise().maxCoeff();
  const Eigen::RowVector3d centre = (lo + hi) / 2;
  const double radius = (hi - lo).norm() / 2;
  Eigen::RowVector3d direction(0, 0, 1);
  switch (preset) {
    case CameraPreset::Front: break;
    case CameraPreset::Left: direction << 1, 0, 0; break;
    case CameraPreset::Right: direction << -1, 0, 0; break;
    case CameraPreset::ThreeQuarter: direction << std::sin(0.6), 0.15, std::cos(0.6); break;
  }
  direction.normalize();
  vtkCamera* camera = renderer_->GetActiveCamera();
  camera->SetFocalPoint(centre[0], centre[1], centre[2]);
  const Eigen::RowVector3d eye = centre + direction * radius * 3.6;
  camera->SetPosition(eye[0], eye[1], eye[2]);
  camera->SetViewUp(0, 1, 0);
  camera->SetViewAngle(30);
  renderer_->ResetCameraClippingRange();
}

void MeshScene::add_wireframe(const Mesh& overlay, double red, double green, double blue) {
  // Lifted off the surface along its normals by 0.2 % of its size, so that the edges of a mesh lying on
  // the one below stay in front of it.
  const Eigen::RowVector3d extent = overlay.V.colwise().maxCoeff() - overlay.V.colwise().minCoeff();
  Mesh lifted = overlay;
  lifted.V += 0.002 * extent.norm() * vertex_normals(overlay.V, overlay.F);
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(triangles_of(lifted));
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetRepresentationToWireframe();
  actor->GetProperty()->SetColor(red, green, blue);
  actor->GetProperty()->SetLineWidth(1.0);
  actor->GetProperty()->LightingOff();
  renderer_->AddActor(actor);
}

}  // namespace ledvae
