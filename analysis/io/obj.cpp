#include <cstdlib>
#include <cstring>
#include <vector>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/io/mesh_io.h"

namespace ledvae {

Mesh read_obj(const std::filesystem::path& path) {
  const std::string bytes = read_file_bytes(path);
  const std::string file = path.string();
  std::vector<double> v;
  std::vector<int> f;
  size_t pos = 0;
  long long line_number = 0;
  while (pos < bytes.size()) {
    size_t end = bytes.find('\n', pos);
    if (end == std::string::npos) end = bytes.size();
    const char* p = bytes.data() + pos;
    const char* line_end = bytes.data() + end;
    pos = end + 1;
    ++line_number;
    while (p < line_end && (*p == ' ' || *p == '\t')) ++p;
    if (line_end - p < 2 || (p[1] != ' ' && p[1] != '\t')) continue;  // vt, vn, comments, groups, ...
    const std::string where = file + ": line " + std::to_string(line_number);
    if (p[0] == 'v') {
      const std::string text(p + 1, line_end);
      const char* s = text.c_str();
      for (int c = 0; c < 3; ++c) {
        char* next = nullptr;
        const double value = std::strtod(s, &next);
        if (next == s) throw InputError(where + ": vertex needs three coordinates");
        v.push_back(value);
        s = next;
      }
    } else if (p[0] == 'f') {
      const std::string text(p + 1, line_end);
      const char* s = text.c_str();
      int corners = 0;
      int face[3] = {0, 0, 0};
      for (;;) {
        while (*s == ' ' || *s == '\t' || *s == '\r') ++s;
        if (*s == '\0') break;
        char* next = nullptr;
        const long index = std::strtol(s, &next, 10);
        if (next == s || index == 0) throw InputError(where + ": malformed face corner");
        const long vertex_count = static_cast<long>(v.size() / 3);
        const long zero_based = index > 0 ? index - 1 : vertex_count + index;
        if (zero_based < 0 || zero_based >= vertex_count)
          throw InputError(where + ": face refers to vertex " + std::to_string(index) + ", but only " +
                           std::to_string(vertex_count) + " vertices precede it");
        if (corners < 3) face[corners] = static_cast<int>(zero_based);
        ++corners;
        s = next;
        while (*s && *s != ' ' && *s != '\t' && *s != '\r') ++s;  // skip /t/n
      }
      if (corners != 3)
        throw InputError(where + ": face " + std::to_string(f.size() / 3) + " has " + std::to_string(corners) +
                         " vertices; only triangle meshes are supported");
      f.insert(f.end(), face, face + 3);
    }
  }
  if (v.empty()) throw InputError(file + ": OBJ file has no vertices");
  Mesh mesh;
  mesh.V = Eigen::Map<const Vertices>(v.data(), static_cast<Eigen::Index>(v.size() / 3), 3);
  mesh.F = Eigen::Map<const Faces>(f.data(), static_cast<Eigen::Index>(f.size() / 3), 3);
  return mesh;
}

void write_obj(const std::filesystem::path& path, const Mesh& mesh) {
  write_file_atomically(path, [&](std::ostream& out) {
    out.precision(9);
    out << "# written by ledvae\n";
    for (Eigen::Index i = 0; i < mesh.V.rows(); ++i)
      out << "v " << mesh.V(i, 0) << ' ' << mesh.V(i, 1) << ' ' << mesh.V(i, 2) << '\n';
    for (Eigen::Index i = 0; i < mesh.F.rows(); ++i)
      out << "f " << mesh.F(i, 0) + 1 << ' ' << mesh.F(i, 1) + 1 << ' ' << mesh.F(i, 2) + 1 << '\n';
  });
}

}  // namespace ledvae
