#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <array>
#include <vector>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/io/mesh_io.h"

namespace ledvae {

namespace {

// STL repeats each corner per facet; corners with bit-identical coordinates become one vertex, in the
// order first met. Facets whose corners weld together (zero area by construction) are dropped.
class CornerWelder {
 public:
  int vertex_of(const std::array<float, 3>& p) {
    std::array<std::uint32_t, 3> key;
    std::memcpy(key.data(), p.data(), sizeof key);
    const auto [it, inserted] = index_.emplace(key, static_cast<int>(points_.size()));
    if (inserted) points_.push_back(p);
    return it->second;
  }
  void add_facet(const std::array<std::array<float, 3>, 3>& corners) {
    const int a = vertex_of(corners[0]), b = vertex_of(corners[1]), c = vertex_of(corners[2]);
    if (a != b && b != c && a != c) faces_.push_back({a, b, c});
  }
  Mesh mesh() const {
    Mesh m;
    m.V.resize(static_cast<Eigen::Index>(points_.size()), 3);
    for (size_t i = 0; i < points_.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) << points_[i][0], points_[i][1], points_[i][2];
    m.F.resize(static_cast<Eigen::Index>(faces_.size()), 3);
    for (size_t f = 0; f < faces_.size(); ++f) m.F.row(static_cast<Eigen::Index>(f)) << faces_[f][0], faces_[f][1], faces_[f][2];
    return m;
  }

 private:
  std::map<std::array<std::uint32_t, 3>, int> index_;
  std::vector<std::array<float, 3>> points_;
  std::vector<std::array<int, 3>> faces_;
};

void check_finite(const std::array<float, 3>& p, const std::string& where) {
  if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) throw InputError(where + ": a non-finite coordinate");
}

Mesh parse_binary_stl(const std::string& bytes, const std::string& name, std::uint32_t count) {
  CornerWelder welder;
  for (std::uint32_t f = 0; f < count; ++f) {
    const char* facet = bytes.data() + 84 + 50 * static_cast<size_t>(f);
    std::array<std::array<float, 3>, 3> corners;
    for (int c = 0; c < 3; ++c) {
      std::memcpy(corners[c].data(), facet + 12 + 12 * c, 12);  // after the facet normal
      check_finite(corners[c], name + ": facet " + std::to_string(f));
    }
    welder.add_facet(corners);
  }
  return welder.mesh();
}

Mesh parse_ascii_stl(const std::string& bytes, const std::string& name) {
  std::istringstream in(bytes);
  std::string word, line_text;
  CornerWelder welder;
  std::array<std::array<float, 3>, 3> corners;
  int corner = 0;
  long long line = 0;
  while (std::getline(in, line_text)) {
    ++line;
    std::istringstream words(line_text);
    if (!(words >> word) || word != "vertex") {
      if (word == "endloop") {
        if (corner != 3)
          throw InputError(name + ": line " + std::to_string(line) + ": a facet with " + std::to_string(corner) +
                           " vertices; only triangles are supported");
        welder.add_facet(corners);
        corner = 0;
      }
      continue;
    }
    const std::string where = name + ": line " + std::to_string(line);
    if (corner == 3) throw InputError(where + ": a facet with more than 3 vertices; only triangles are supported");
    std::array<float, 3>& p = corners[static_cast<size_t>(corner++)];
    for (float& x : p) {
      std::string number;
      if (!(words >> number)) throw InputError(where + ": 'vertex' needs three coordinates");
      char* end = nullptr;
      x = std::strtof(number.c_str(), &end);
      if (end == number.c_str() || *end != '\0') throw InputError(where + ": '" + number + "' is not a number");
    }
    check_finite(p, where);
  }
  return welder.mesh();
}

}  // namespace

Mesh parse_stl(const std::string& bytes, const std::string& name) {
  // A binary STL is 80 header bytes, a facet count and 50 bytes per facet; its header may begin
  // with "solid" too, so the size decides first.
  if (bytes.size() >= 84) {
    std::uint32_t count = 0;
    std::memcpy(&count, bytes.data() + 80, 4);
    if (84 + 50 * static_cast<unsigned long long>(count) == bytes.size()) return parse_binary_stl(bytes, name, count);
  }
  if (bytes.compare(0, 5, "solid") == 0) return parse_ascii_stl(bytes, name);
  if (bytes.size() >= 84) {
    std::uint32_t count = 0;
    std::memcpy(&count, bytes.data() + 80, 4);
    throw InputError(name + ": binary STL header declares " + std::to_string(count) + " facets (" +
                     std::to_string(84 + 50 * static_cast<unsigned long long>(count)) + " bytes) but the file has " +
                     std::to_string(bytes.size()) + " bytes");
  }
  throw InputError(name + ": not an STL file (too short for binary STL, and no 'solid' line)");
}

Mesh read_stl(const std::filesystem::path& path) { return parse_stl(read_file_bytes(path), path.string()); }

void write_stl(const std::filesystem::path& path, const Mesh& mesh) {
  write_file_atomically(path, [&](std::ostream& out) {
    std::string header(80, ' ');
    header.replace(0, 20, "binary STL by ledvae");
    out.write(header.data(), 80);
    const auto count = static_cast<std::uint32_t>(mesh.F.rows());
    out.write(reinterpret_cast<const char*>(&count), 4);
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
      const Eigen::RowVector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
      Eigen::RowVector3d n = (b - a).cross(c - a);
      if (n.norm() > 0) n.normalize();
      float values[12];
      for (int k = 0; k < 3; ++k) {
        values[k] = static_cast<float>(n[k]);
        values[3 + k] = static_cast<float>(a[k]);
        values[6 + k] = static_cast<float>(b[k]);
        values[9 + k] = static_cast<float>(c[k]);
      }
      out.write(reinterpret_cast<const char*>(values), sizeof values);
      const std::uint16_t attributes = 0;
      out.write(reinterpret_cast<const char*>(&attributes), 2);
    }
  });
}

}  // namespace ledvae
