#include "analysis/shape/shape_pca.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <cmath>
#include <string>

#include "analysis/core/errors.h"
#include "analysis/io/npy.h"
#include "analysis/shape/model_directory.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

// The leading `components` principal axes of centred rows (n x d), through the n x n Gram matrix
// (training sets are far smaller than 3N), scaled by sqrt(lambda): d x components. Axes whose Gram
// eigenvalue is below 1e-12 of the largest (rank below the count asked) are left zero.
void principal_columns(const Eigen::MatrixXd& centred, int components, Eigen::MatrixXd& columns, Eigen::VectorXd& variances) {
  const Eigen::Index n = centred.rows();
  columns.setZero(centred.cols(), components);
  variances.setZero(components);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> gram(centred * centred.transpose());
  const double largest = gram.eigenvalues().size() ? gram.eigenvalues()[n - 1] : 0.0;
  for (int c = 0; c < components && c < n; ++c) {
    const double value = gram.eigenvalues()[n - 1 - c];
    if (!(value > 1e-12 * largest) || value <= 0) break;
    const Eigen::VectorXd axis = centred.transpose() * gram.eigenvectors().col(n - 1 - c) / std::sqrt(value);
    variances[c] = value / static_cast<double>(n - 1);
    columns.col(c) = axis * std::sqrt(variances[c]);
  }
}

void check_training_shapes(const Eigen::MatrixXd& shapes, int components, const char* what) {
  if (shapes.rows() < 2) throw InputError(std::string(what) + ": " + std::to_string(shapes.rows()) + " training shapes; at least two are needed");
  if (shapes.cols() % 3 != 0) throw InputError(std::string(what) + ": shape rows must hold 3 coordinates per vertex");
  if (components < 1) throw UsageError(std::string(what) + ": at least one component is needed");
}

}  // namespace

LinearShapeModel fit_global_pca(const Eigen::MatrixXd& shapes, int components) {
  check_training_shapes(shapes, components, "PCA");
  LinearShapeModel m;
  m.mean = shapes.colwise().mean();
  principal_columns(shapes.rowwise() - m.mean, components, m.basis, m.variances);
  m.column_regions.assign(static_cast<size_t>(components), -1);
  return m;
}

LinearShapeModel fit_pca_bundle(const Eigen::MatrixXd& shapes, const std::vector<std::vector<int>>& regions, int per_region) {
  check_training_shapes(shapes, per_region, "PCA bundle");
  LinearShapeModel m;
  m.mean = shapes.colwise().mean();
  const Eigen::Index columns = static_cast<Eigen::Index>(regions.size()) * per_region, n = shapes.rows();
  m.basis.setZero(shapes.cols(), columns);
  m.variances.setZero(columns);
  for (size_t r = 0; r < regions.size(); ++r) {
    const std::vector<int>& vertices = regions[r];
    Eigen::MatrixXd region(n, 3 * static_cast<Eigen::Index>(vertices.size()));
    for (size_t i = 0; i < vertices.size(); ++i) {
      if (vertices[i] < 0 || 3 * static_cast<Eigen::Index>(vertices[i]) + 2 >= shapes.cols())
        throw InputError("PCA bundle: region vertex " + std::to_string(vertices[i]) + " is outside the shapes");
      region.middleCols(3 * static_cast<Eigen::Index>(i), 3) =
          (shapes.middleCols(3 * vertices[i], 3).rowwise() - m.mean.segment(3 * vertices[i], 3));
    }
    Eigen::MatrixXd local;
    Eigen::VectorXd variances;
    principal_columns(region, per_region, local, variances);
    const Eigen::Index first = static_cast<Eigen::Index>(r) * per_region;
    for (size_t i = 0; i < vertices.size(); ++i)
      m.basis.block(3 * vertices[i], first, 3, per_region) = local.middleRows(3 * static_cast<Eigen::Index>(i), 3);
    m.variances.segment(first, per_region) = variances;
    for (int c = 0; c < per_region; ++c) m.column_regions.push_back(static_cast<int>(r));
  }
  return m;
}

Eigen::MatrixXd linear_codes(const LinearShapeModel& m, const Eigen::MatrixXd& shapes) {
  if (shapes.cols() != m.mean.size())
    throw InputError("linear shape model: shapes of " + std::to_string(shapes.cols() / 3) + " vertices; the model has " +
                     std::to_string(m.vertex_count()));
  Eigen::MatrixXd codes = (shapes.rowwise() - m.mean) * m.basis;
  for (Eigen::Index k = 0; k < codes.cols(); ++k) codes.col(k) *= m.variances[k] > 0 ? 1.0 / m.variances[k] : 0.0;
  return codes;  // |b_k|^2 = lambda_k
}

Eigen::MatrixXd linear_shapes(const LinearShapeModel& m, const Eigen::MatrixXd& codes) {
  if (codes.cols() != m.basis.cols())
    throw InputError("codes have " + std::to_string(codes.cols()) + " columns; the model's latent size is " +
                     std::to_string(m.basis.cols()));
  return (codes * m.basis.transpose()).rowwise() + m.mean;
}

Eigen::RowVectorXd fit_linear_vertices(const LinearShapeModel& m, const Eigen::RowVectorXd& start, const std::vector<int>& vertices,
                                       const Vertices& targets, const std::vector<int>& latents) {
  if (start.size() != m.basis.cols()) throw UsageError("the start code has " + std::to_string(start.size()) + " entries; the model's latent size is " + std::to_string(m.basis.cols()));
  if (vertices.empty() || static_cast<Eigen::Index>(vertices.size()) != targets.rows())
    throw UsageError("direct manipulation needs one target per selected vertex");
  const Eigen::RowVectorXd current = linear_shapes(m, start);
  Eigen::MatrixXd a(3 * static_cast<Eigen::Index>(vertices.size()), static_cast<Eigen::Index>(latents.size()));
  Eigen::VectorXd residual(a.rows());
  for (size_t i = 0; i < vertices.size(); ++i) {
    const int v = vertices[i];
    if (v < 0 || v >= m.vertex_count()) throw UsageError("vertex " + std::to_string(v) + " is not one of the template's " + std::to_string(m.vertex_count()));
    for (int c = 0; c < 3; ++c) {
      const Eigen::Index row = 3 * static_cast<Eigen::Index>(i) + c;
      residual[row] = targets(static_cast<Eigen::Index>(i), c) - current[3 * v + c];
      for (size_t j = 0; j < latents.size(); ++j) {
        if (latents[j] < 0 || latents[j] >= m.basis.cols()) throw UsageError("latent " + std::to_string(latents[j]) + " is out of range");
        a(row, static_cast<Eigen::Index>(j)) = m.basis(3 * v + c, latents[j]);
      }
    }
  }
  Eigen::RowVectorXd z = start;
  if (latents.empty()) return z;
  const Eigen::VectorXd step = a.completeOrthogonalDecomposition().solve(residual);  // the least-norm minimiser
  for (size_t j = 0; j < latents.size(); ++j) z[latents[j]] += step[static_cast<Eigen::Index>(j)];
  return z;
}

Eigen::RowVectorXd flatten_vertices(const Vertices& v) {
  Eigen::RowVectorXd row(v.rows() * 3);
  for (Eigen::Index i = 0; i < v.rows(); ++i) row.segment(3 * i, 3) = v.row(i);
  return row;
}

Vertices unflatten_vertices(const Eigen::RowVectorXd& row) {
  Vertices v(row.size() / 3, 3);
  for (Eigen::Index i = 0; i < v.rows(); ++i) v.row(i) = row.segment(3 * i, 3);
  return v;
}

void write_linear_shape_model(const fs::path& folder, const LinearShapeModel& m) {
  fs::create_directories(folder);
  write_npy_matrix<double>(ModelDirectory::linear_basis(folder), m.basis);
  write_npy_matrix<double>(ModelDirectory::linear_variances(folder), m.variances, true);
  write_npy_matrix<double>(ModelDirectory::linear_mean(folder), unflatten_vertices(m.mean));
  std::vector<std::int64_t> regions(m.column_regions.begin(), m.column_regions.end());
  write_npy<std::int64_t>(ModelDirectory::linear_column_regions(folder), regions.data(), {static_cast<std::int64_t>(regions.size())});
}

LinearShapeModel read_linear_shape_model(const fs::path& folder) {
  if (!fs::is_directory(folder)) throw InputError(folder.string() + ": no linear shape model (run `ledvae train --arch pca`)");
  LinearShapeModel m;
  m.basis = read_npy_matrix(ModelDirectory::linear_basis(folder));
  m.variances = read_npy_matrix(ModelDirectory::linear_variances(folder)).col(0);
  const Eigen::MatrixXd mean = read_npy_matrix(ModelDirectory::linear_mean(folder));
  if (mean.cols() != 3 || 3 * mean.rows() != m.basis.rows())
    throw InputError(ModelDirectory::linear_mean(folder).string() + ": expected " + std::to_string(m.basis.rows() / 3) +
                     " x 3 (the basis' vertices)");
  m.mean = flatten_vertices(mean);
  for (std::int64_t r : read_npy_integers(ModelDirectory::linear_column_regions(folder))) m.column_regions.push_back(static_cast<int>(r));
  if (m.variances.size() != m.basis.cols() || static_cast<Eigen::Index>(m.column_regions.size()) != m.basis.cols())
    throw InputError(folder.string() + ": variances.npy and column_regions.npy must have one entry per basis column (" +
                     std::to_string(m.basis.cols()) + ")");
  return m;
}

}  // namespace ledvae
