#include "analysis/io/npy.h"

#include <cstring>
#include <limits>
#include <sstream>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"

namespace ledvae {

std::int64_t NpyHeader::element_count() const {
  std::int64_t n = 1;
  for (auto s : shape) n *= s;  // parse_npy_header refused shapes whose product overflows
  return n;
}

int NpyHeader::element_size() const { return dtype[2] == '8' ? 8 : 4; }

std::string make_npy_header(const std::string& dtype, const std::vector<std::int64_t>& shape) {
  std::string tuple;
  for (size_t i = 0; i < shape.size(); ++i) tuple += (i ? ", " : "") + std::to_string(shape[i]);
  if (shape.size() == 1) tuple += ",";
  std::string text = "{'descr': '" + dtype + "', 'fortran_order': False, 'shape': (" + tuple + "), }";
  const size_t unpadded = 10 + text.size() + 1;
  text.append((64 - unpadded % 64) % 64, ' ');
  text += '\n';
  std::string header = "\x93NUMPY";
  header += '\x01';
  header += '\x00';
  const auto length = static_cast<std::uint16_t>(text.size());
  header += static_cast<char>(length & 0xff);
  header += static_cast<char>(length >> 8);
  return header + text;
}

template <typename T>
void write_npy(const std::filesystem::path& path, const T* data, const std::vector<std::int64_t>& shape) {
  std::int64_t n = 1;
  for (auto s : shape) n *= s;
  write_file_atomically(path, [&](std::ostream& out) {
    const std::string header = make_npy_header(npy_dtype<T>(), shape);
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n * sizeof(T)));
  });
}
template void write_npy<float>(const std::filesystem::path&, const float*, const std::vector<std::int64_t>&);
template void write_npy<double>(const std::filesystem::path&, const double*, const std::vector<std::int64_t>&);
template void write_npy<std::int32_t>(const std::filesystem::path&, const std::int32_t*, const std::vector<std::int64_t>&);
template void write_npy<std::int64_t>(const std::filesystem::path&, const std::int64_t*, const std::vector<std::int64_t>&);

NpyHeader parse_npy_header(const std::string& bytes, const std::string& file) {
  if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0) throw InputError(file + ": not a .npy file");
  const int major = static_cast<unsigned char>(bytes[6]);
  size_t length = 0, start = 0;
  if (major == 1) {
    length = static_cast<unsigned char>(bytes[8]) | (static_cast<size_t>(static_cast<unsigned char>(bytes[9])) << 8);
    start = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw InputError(file + ": truncated .npy header");
    for (int i = 0; i < 4; ++i) length |= static_cast<size_t>(static_cast<unsigned char>(bytes[8 + i])) << (8 * i);
    start = 12;
  } else {
    throw InputError(file + ": unsupported .npy version " + std::to_string(major));
  }
  if (bytes.size() < start + length) throw InputError(file + ": truncated .npy header");
  const std::string dict = bytes.substr(start, length);
  NpyHeader h;
  h.data_offset = start + length;
  auto value_of = [&](const std::string& key) -> std::string {
    const size_t k = dict.find("'" + key + "'");
    if (k == std::string::npos) throw InputError(file + ": .npy header lacks '" + key + "'");
    const size_t colon = dict.find(':', k);
    const size_t begin = colon == std::string::npos ? colon : dict.find_first_not_of(" ", colon + 1);
    // A key without a value made substr throw out_of_range: an internal error (a fuzzing finding).
    if (begin == std::string::npos) throw InputError(file + ": .npy header key '" + key + "' has no value");
    return dict.substr(begin);
  };
  std::string descr = value_of("descr");
  descr = descr.substr(1, descr.find('\'', 1) - 1);
  if (descr != "<f4" && descr != "<f8" && descr != "<i4" && descr != "<i8")
    throw InputError(file + ": unsupported .npy dtype '" + descr + "' (expected <f4, <f8, <i4 or <i8)");
  h.dtype = descr;
  if (value_of("fortran_order").rfind("False", 0) != 0)
    throw InputError(file + ": Fortran-ordered .npy arrays are not supported (save with C order)");
  const std::string shape = value_of("shape");
  const size_t close = shape.find(')');
  if (shape[0] != '(' || close == std::string::npos)
    throw InputError(file + ": malformed shape '" + shape.substr(0, 20) + "' in the .npy header");
  std::istringstream numbers(shape.substr(1, close - 1));
  std::string token;
  while (std::getline(numbers, token, ',')) {
    if (token.find_first_not_of(" ") == std::string::npos) continue;
    size_t used = 0;
    long long extent = -1;
    try {
      extent = std::stoll(token, &used);
    } catch (const std::exception&) {
    }
    if (extent < 0 || token.find_first_not_of(" ", used) != std::string::npos)
      throw InputError(file + ": malformed shape '" + shape.substr(0, close + 1) + "' in the .npy header");
    h.shape.push_back(extent);
  }
  // A shape whose element count (times 8 bytes) does not fit in 63 bits describes no file: refuse it here,
  // so that element_count() and every byte count derived from it cannot overflow (a fuzzing finding).
  // Each extent must also fit the int indices meshes and tables use: a (0, 10^10) array holds nothing, yet
  // copying it walked 10^10 empty columns (another fuzzing finding).
  std::int64_t count = 1;
  for (const std::int64_t extent : h.shape)
    if (__builtin_mul_overflow(count, extent, &count) || count > (std::numeric_limits<std::int64_t>::max() >> 3) ||
        extent > std::numeric_limits<int>::max())
      throw InputError(file + ": shape '" + shape.substr(0, close + 1) + "' declares more elements than any file can hold");
  return h;
}

NpyArray read_npy(const std::filesystem::path& path) {
  const std::string bytes = read_file_bytes(path);
  const NpyHeader h = parse_npy_header(bytes, path.string());
  const std::int64_t n = h.element_count();
  if (bytes.size() < h.data_offset || static_cast<std::uint64_t>(n) > (bytes.size() - h.data_offset) / static_cast<std::uint64_t>(h.element_size()))
    throw InputError(path.string() + ": .npy file is truncated (" + std::to_string(n) + " elements expected)");
  NpyArray a;
  a.shape = h.shape;
  a.dtype = h.dtype;
  a.values.resize(static_cast<size_t>(n));
  const char* p = bytes.data() + h.data_offset;
  for (std::int64_t i = 0; i < n; ++i) {
    if (h.dtype == "<f4") { float v; std::memcpy(&v, p + 4 * i, 4); a.values[i] = v; }
    else if (h.dtype == "<f8") { double v; std::memcpy(&v, p + 8 * i, 8); a.values[i] = v; }
    else if (h.dtype == "<i4") { std::int32_t v; std::memcpy(&v, p + 4 * i, 4); a.values[i] = v; }
    else { std::int64_t v; std::memcpy(&v, p + 8 * i, 8); a.values[i] = static_cast<double>(v); }
  }
  return a;
}

Eigen::MatrixXd read_npy_matrix(const std::filesystem::path& path) {
  const NpyArray a = read_npy(path);
  if (a.shape.size() == 1)
    return Eigen::Map<const Eigen::VectorXd>(a.values.data(), static_cast<Eigen::Index>(a.shape[0]));
  if (a.shape.size() != 2)
    throw InputError(path.string() + ": expected a 1-D or 2-D array, found " + std::to_string(a.shape.size()) + "-D");
  if (a.values.empty()) return Eigen::MatrixXd(static_cast<Eigen::Index>(a.shape[0]), static_cast<Eigen::Index>(a.shape[1]));
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      a.values.data(), static_cast<Eigen::Index>(a.shape[0]), static_cast<Eigen::Index>(a.shape[1]));
}

std::vector<std::int64_t> read_npy_integers(const std::filesystem::path& path) {
  const NpyArray a = read_npy(path);
  if (a.dtype != "<i4" && a.dtype != "<i8") throw InputError(path.string() + ": expected an integer array");
  return std::vector<std::int64_t>(a.values.begin(), a.values.end());
}

}  // namespace ledvae
