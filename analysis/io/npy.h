// NumPy .npy files, format 1.0/2.0, C order, little-endian: float32 (<f4), float64 (<f8), int32 (<i4),
// int64 (<i8). Writing is atomic; reading converts to the requested element type.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace ledvae {

struct NpyHeader {
  std::string dtype;             // "<f4", "<f8", "<i4", "<i8"
  std::vector<std::int64_t> shape;
  std::size_t data_offset = 0;   // bytes from the start of the file
  std::int64_t element_count() const;
  int element_size() const;
};

// Parses the header at the start of `bytes` (at least the first 10 + header-length bytes).
NpyHeader parse_npy_header(const std::string& bytes, const std::string& name_for_errors);
// A complete header (magic, version 1.0, padding to a multiple of 64 bytes) for the given array.
std::string make_npy_header(const std::string& dtype, const std::vector<std::int64_t>& shape);

template <typename T> const char* npy_dtype();
template <> inline const char* npy_dtype<float>() { return "<f4"; }
template <> inline const char* npy_dtype<double>() { return "<f8"; }
template <> inline const char* npy_dtype<std::int32_t>() { return "<i4"; }
template <> inline const char* npy_dtype<std::int64_t>() { return "<i8"; }

template <typename T>
void write_npy(const std::filesystem::path& path, const T* data, const std::vector<std::int64_t>& shape);

// A row-major matrix (1-D when as_vector).
template <typename T, typename Derived>
void write_npy_matrix(const std::filesystem::path& path, const Eigen::MatrixBase<Derived>& m, bool as_vector = false) {
  const Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rowmajor = m.template cast<T>();
  std::vector<std::int64_t> shape = {rowmajor.rows(), rowmajor.cols()};
  if (as_vector) shape = {rowmajor.size()};
  write_npy<T>(path, rowmajor.data(), shape);
}

struct NpyArray {
  std::string dtype;
  std::vector<std::int64_t> shape;
  std::vector<double> values;  // converted to double, C order
};
NpyArray read_npy(const std::filesystem::path& path);
// 2-D array as an Eigen matrix (a 1-D array becomes a column); InputError on other ranks.
Eigen::MatrixXd read_npy_matrix(const std::filesystem::path& path);
std::vector<std::int64_t> read_npy_integers(const std::filesystem::path& path);

}  // namespace ledvae
