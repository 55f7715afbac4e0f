// numpy arrays <-> the engine's Eigen types for the Python module: results own their buffers (the Eigen
// matrix is moved into a capsule, no copy); inputs of any numeric dtype and layout are converted once to
// C-contiguous float64 / int32, and anything else (strings, objects, wrong shapes) is a UsageError naming
// the argument and the expected shape.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "analysis/core/errors.h"
#include "analysis/geometry/mesh.h"

namespace ledvae {
namespace python {

namespace py = pybind11;

template <class Matrix>
inline py::array_t<typename Matrix::Scalar> owned_array(Matrix&& matrix, std::vector<py::ssize_t> shape) {
  using Scalar = typename Matrix::Scalar;
  auto* owner = new Matrix(std::move(matrix));
  py::capsule free_when_done(owner, [](void* p) { delete static_cast<Matrix*>(p); });
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t stride = sizeof(Scalar);
  for (size_t i = shape.size(); i-- > 0;) {
    strides[i] = stride;
    stride *= shape[i];
  }
  return py::array_t<Scalar>(shape, strides, owner->data(), free_when_done);
}

inline py::array_t<double> vertices_array(Vertices v) {
  const py::ssize_t rows = v.rows();
  return owned_array(std::move(v), {rows, 3});
}

inline py::array_t<double> matrix_array(const Eigen::MatrixXd& m) {
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  RowMajor r = m;
  const py::ssize_t rows = r.rows(), cols = r.cols();
  return owned_array(std::move(r), {rows, cols});
}

inline py::array_t<double> vector_array(Eigen::VectorXd v) {
  const py::ssize_t n = v.size();
  return owned_array(std::move(v), {n});
}

// A numeric array of the given dimensions (-1: any) as C-contiguous float64 / int32; UsageError naming
// the argument otherwise (strings, objects, wrong shapes), never a crash.
template <class Scalar>
inline py::array_t<Scalar, py::array::c_style> numeric_array(const py::object& object, const std::string& what, std::vector<py::ssize_t> dims,
                                                      const std::string& expected) {
  py::array_t<Scalar, py::array::c_style | py::array::forcecast> a;
  try {
    const py::array as_array = py::array::ensure(object);
    if (!as_array || !(py::isinstance<py::array_t<double>>(as_array) || as_array.dtype().kind() == 'f' || as_array.dtype().kind() == 'i' ||
                       as_array.dtype().kind() == 'u'))
      throw UsageError(what + ": expected a numeric array " + expected + ", got " +
                       std::string(py::str(py::type::of(object).attr("__name__"))) +
                       (as_array ? " of dtype " + std::string(py::str(as_array.dtype())) : std::string()));
    a = py::array_t<Scalar, py::array::c_style | py::array::forcecast>::ensure(as_array);
  } catch (const py::error_already_set&) {
    throw UsageError(what + ": expected a numeric array " + expected);
  }
  if (!a) throw UsageError(what + ": expected a numeric array " + expected);
  bool ok = a.ndim() == static_cast<py::ssize_t>(dims.size());
  for (size_t i = 0; ok && i < dims.size(); ++i) ok = dims[i] < 0 || a.shape(static_cast<py::ssize_t>(i)) == dims[i];
  if (!ok) {
    std::string shape = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
    throw UsageError(what + ": expected an array " + expected + ", got shape " + shape + (a.ndim() == 1 ? ",)" : ")"));
  }
  return a;
}

inline Vertices to_vertices(const py::array_t<double, py::array::c_style>& a, py::ssize_t first = -1) {
  const py::ssize_t n = a.ndim() == 3 ? a.shape(1) : a.shape(0);
  const double* data = a.data() + (first >= 0 ? first * n * 3 : 0);
  return Eigen::Map<const Vertices>(data, n, 3);
}

inline Vertices vertices_from(const py::object& object, const std::string& what) {
  return to_vertices(numeric_array<double>(object, what, {-1, 3}, "of shape (N, 3)"));
}

inline Faces faces_from(const py::object& object, const std::string& what) {
  const auto a = numeric_array<int>(object, what, {-1, 3}, "of shape (M, 3)");
  return Eigen::Map<const Faces>(a.data(), a.shape(0), 3);
}

// One mesh (N, 3) or a stack (M, N, 3); `single` says which was given.
inline std::vector<Vertices> meshes_from(const py::object& object, const std::string& what, bool* single) {
  const py::array any = py::array::ensure(object);
  const bool stacked = any && any.ndim() == 3;
  const auto a = stacked ? numeric_array<double>(object, what, {-1, -1, 3}, "of shape (M, N, 3)")
                         : numeric_array<double>(object, what, {-1, 3}, "of shape (N, 3) or (M, N, 3)");
  std::vector<Vertices> meshes;
  if (stacked)
    for (py::ssize_t m = 0; m < a.shape(0); ++m) meshes.push_back(to_vertices(a, m));
  else
    meshes.push_back(to_vertices(a));
  *single = !stacked;
  return meshes;
}

inline py::array_t<double> meshes_array(std::vector<Vertices> meshes, bool single) {
  if (single && meshes.size() == 1) return vertices_array(std::move(meshes[0]));
  const py::ssize_t m = static_cast<py::ssize_t>(meshes.size()), n = meshes.empty() ? 0 : meshes[0].rows();
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> all(m, n * 3);
  for (py::ssize_t i = 0; i < m; ++i)
    all.row(i) = Eigen::Map<const Eigen::RowVectorXd>(meshes[static_cast<size_t>(i)].data(), n * 3);
  return owned_array(std::move(all), {m, n, 3});
}

}  // namespace python
}  // namespace ledvae
