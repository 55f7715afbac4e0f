#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/io/mesh_io.h"

namespace ledvae {
namespace {

enum class PlyType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::Float32;
  bool is_list = false;
  PlyType count_type = PlyType::UInt8;
};

struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { Ascii, BinaryLittle, BinaryBig };

PlyType parse_type(const std::string& t, const std::string& file, int line) {
  if (t == "char" || t == "int8") return PlyType::Int8;
  if (t == "uchar" || t == "uint8") return PlyType::UInt8;
  if (t == "short" || t == "int16") return PlyType::Int16;
  if (t == "ushort" || t == "uint16") return PlyType::UInt16;
  if (t == "int" || t == "int32") return PlyType::Int32;
  if (t == "uint" || t == "uint32") return PlyType::UInt32;
  if (t == "float" || t == "float32") return PlyType::Float32;
  if (t == "double" || t == "float64") return PlyType::Float64;
  throw InputError(file + ": header line " + std::to_string(line) + ": unknown property type '" + t + "'");
}

int type_size(PlyType t) {
  switch (t) {
    case PlyType::Int8: case PlyType::UInt8: return 1;
    case PlyType::Int16: case PlyType::UInt16: return 2;
    case PlyType::Int32: case PlyType::UInt32: case PlyType::Float32: return 4;
    case PlyType::Float64: return 8;
  }
  return 0;
}

// Reads items from the body: binary with or without byte swapping, or ascii tokens.
class PlyBody {
 public:
  PlyBody(const std::string& bytes, size_t offset, PlyFormat format, const std::string& file)
      : bytes_(bytes), pos_(offset), format_(format), file_(file) {
    const unsigned one = 1;
    const bool host_little = *reinterpret_cast<const unsigned char*>(&one) == 1;
    swap_ = (format == PlyFormat::BinaryLittle) != host_little;
  }

  double read(PlyType type, const char* what) {
    if (format_ == PlyFormat::Ascii) return read_ascii(type, what);
    const int size = type_size(type);
    if (pos_ + size > bytes_.size()) truncated(what);
    unsigned char raw[8];
    std::memcpy(raw, bytes_.data() + pos_, size);
    pos_ += size;
    if (swap_) for (int i = 0; i < size / 2; ++i) std::swap(raw[i], raw[size - 1 - i]);
    switch (type) {
      case PlyType::Int8: { int8_t v; std::memcpy(&v, raw, 1); return v; }
      case PlyType::UInt8: return raw[0];
      case PlyType::Int16: { int16_t v; std::memcpy(&v, raw, 2); return v; }
      case PlyType::UInt16: { uint16_t v; std::memcpy(&v, raw, 2); return v; }
      case PlyType::Int32: { int32_t v; std::memcpy(&v, raw, 4); return v; }
      case PlyType::UInt32: { uint32_t v; std::memcpy(&v, raw, 4); return v; }
      case PlyType::Float32: { float v; std::memcpy(&v, raw, 4); return v; }
      case PlyType::Float64: { double v; std::memcpy(&v, raw, 8); return v; }
    }
    return 0;
  }

  // What is being read, for error messages; composed only when an error is thrown.
  void set_context(const char* kind, long long index, long long count) {
    context_kind_ = kind;
    context_index_ = index;
    context_count_ = count;
  }

 private:
  double read_ascii(PlyType type, const char* what) {
    while (pos_ < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[pos_]))) ++pos_;
    if (pos_ >= bytes_.size()) truncated(what);
    const char* begin = bytes_.data() + pos_;
    char* end = nullptr;
    const double value = std::strtod(begin, &end);
    if (end == begin)
      throw InputError(file_ + ": " + context() + ": expected a number for " + what + ", found '" +
                       std::string(begin, std::min<size_t>(12, bytes_.size() - pos_)) + "'");
    pos_ += static_cast<size_t>(end - begin);
    if (type != PlyType::Float32 && type != PlyType::Float64 && value != std::floor(value))
      throw InputError(file_ + ": " + context() + ": expected an integer for " + what);
    return value;
  }

  [[noreturn]] void truncated(const char* what) const {
    throw InputError(file_ + ": file is truncated: " + context() + " (reading " + what + ")");
  }

  const std::string& bytes_;
  size_t pos_;
  PlyFormat format_;
  const std::string& file_;
  bool swap_ = false;
  const char* context_kind_ = "header";
  long long context_index_ = 0;
  long long context_count_ = 0;
  std::string context() const {
    return std::string(context_kind_) + " " + std::to_string(context_index_) + " of " +
           std::to_string(context_count_);
  }
};

}  // namespace

// A list's length as read (ASCII may say anything: 7.7e30 for a uchar length made the cast undefined,
// a fuzzing finding): a non-negative integer within int range, else InputError.
long long list_length(double value, const std::string& file) {
  if (!(value >= 0 && value <= std::numeric_limits<int>::max() && value == std::floor(value)))
    throw InputError(file + ": list length " + std::to_string(value) + " is not a count");
  return static_cast<long long>(value);
}

// Every element's count against the bytes after the header, before anything is allocated: binary
// records take at least their fixed sizes (a list at least its count), ASCII ones two characters a
// value. A count that needs more than twice the file is a corrupt header, not a reason to allocate; a
// shortfall below that is left to the body's reader, which names the element and record that is cut.
void require_room_for_elements(const std::vector<PlyElement>& elements, PlyFormat format, size_t available, const std::string& file) {
  long double needed = 0;
  for (const PlyElement& e : elements) {
    long double record = 0;
    for (const PlyProperty& p : e.properties)
      record += format == PlyFormat::Ascii ? 2 : type_size(p.is_list ? p.count_type : p.type);
    needed += record * static_cast<long double>(e.count);
  }
  if (needed > 2.0L * static_cast<long double>(available) + 4096) {
    std::string counts;
    for (const PlyElement& e : elements) counts += (counts.empty() ? "" : ", ") + std::to_string(e.count) + " " + e.name;
    char bytes_needed[64];
    std::snprintf(bytes_needed, sizeof bytes_needed, "%.3Lg", needed);
    throw InputError(file + ": the header declares " + counts + ", which need at least " + bytes_needed + " bytes, but only " +
                     std::to_string(available) + " follow the header (a corrupt count, or a truncated file)");
  }
}

Mesh parse_ply(const std::string& bytes, const std::string& file) {
  // ---- header
  size_t pos = 0;
  int line_number = 0;
  auto next_line = [&]() -> std::string {
    if (pos >= bytes.size()) throw InputError(file + ": PLY header has no end_header line");
    size_t end = bytes.find('\n', pos);
    if (end == std::string::npos) end = bytes.size();
    std::string line = bytes.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return line;
  };
  if (next_line() != "ply") throw InputError(file + ": not a PLY file (first line is not 'ply')");
  PlyFormat format = PlyFormat::Ascii;
  bool have_format = false;
  std::vector<PlyElement> elements;
  for (;;) {
    const std::string line = next_line();
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "end_header") break;
    if (keyword.empty() || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "format") {
      std::string f;
      words >> f;
      if (f == "ascii") format = PlyFormat::Ascii;
      else if (f == "binary_little_endian") format = PlyFormat::BinaryLittle;
      else if (f == "binary_big_endian") format = PlyFormat::BinaryBig;
      else throw InputError(file + ": header line " + std::to_string(line_number) + ": unknown format '" + f + "'");
      have_format = true;
    } else if (keyword == "element") {
      PlyElement e;
      std::string rest;
      if (!(words >> e.name >> e.count) || e.count < 0 || (words >> rest))
        throw InputError(file + ": header line " + std::to_string(line_number) + ": malformed element line");
      elements.push_back(e);
    } else if (keyword == "property") {
      if (elements.empty())
        throw InputError(file + ": header line " + std::to_string(line_number) + ": property before any element");
      PlyProperty p;
      std::string t;
      words >> t;
      if (t == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type >> p.name;
        p.is_list = true;
        p.count_type = parse_type(count_type, file, line_number);
        p.type = parse_type(item_type, file, line_number);
        // A list's length is a count: a float length (NaN, 1e30) made the cast to an integer undefined (a fuzzing finding).
        if (p.count_type == PlyType::Float32 || p.count_type == PlyType::Float64)
          throw InputError(file + ": header line " + std::to_string(line_number) + ": list length type '" + count_type +
                           "' is not an integer type");
      } else {
        p.type = parse_type(t, file, line_number);
        words >> p.name;
      }
      if (p.name.empty())
        throw InputError(file + ": header line " + std::to_string(line_number) + ": property without a name");
      elements.back().properties.push_back(p);
    } else {
      throw InputError(file + ": header line " + std::to_string(line_number) + ": unknown keyword '" + keyword + "'");
    }
  }
  if (!have_format) throw InputError(file + ": PLY header has no format line");
  // Records without properties take no bytes, so the size check cannot bound their count (a fuzzed
  // header declared 2e9 of them and the reader spent minutes walking nothing).
  for (const PlyElement& e : elements)
    if (e.properties.empty() && e.count > 0)
      throw InputError(file + ": element '" + e.name + "' declares " + std::to_string(e.count) + " records but no properties");
  require_room_for_elements(elements, format, bytes.size() - pos, file);

  // ---- body
  Mesh mesh;
  bool have_vertices = false;
  PlyBody body(bytes, pos, format, file);
  for (const PlyElement& e : elements) {
    if (e.name == "vertex") {
      int ix = -1, iy = -1, iz = -1, ic[4] = {-1, -1, -1, -1};
      for (int k = 0; k < static_cast<int>(e.properties.size()); ++k) {
        const std::string& n = e.properties[k].name;
        if (e.properties[k].is_list) continue;
        if (n == "x") ix = k; else if (n == "y") iy = k; else if (n == "z") iz = k;
        else if (n == "red") ic[0] = k; else if (n == "green") ic[1] = k;
        else if (n == "blue") ic[2] = k; else if (n == "alpha") ic[3] = k;
      }
      if (ix < 0 || iy < 0 || iz < 0) throw InputError(file + ": vertex element lacks x, y or z");
      const bool colours = ic[0] >= 0 && ic[1] >= 0 && ic[2] >= 0;
      mesh.V.resize(e.count, 3);
      if (colours) mesh.C.resize(e.count, 4);
      std::vector<double> values(e.properties.size());
      for (long long i = 0; i < e.count; ++i) {
        body.set_context("vertex", i, e.count);
        for (size_t k = 0; k < e.properties.size(); ++k) {
          const PlyProperty& p = e.properties[k];
          if (p.is_list) {
            const auto n = list_length(body.read(p.count_type, p.name.c_str()), file);
            for (long long j = 0; j < n; ++j) body.read(p.type, p.name.c_str());
            values[k] = 0;
          } else {
            values[k] = body.read(p.type, p.name.c_str());
          }
        }
        mesh.V(i, 0) = values[ix];
        mesh.V(i, 1) = values[iy];
        mesh.V(i, 2) = values[iz];
        if (colours) {
          for (int c = 0; c < 4; ++c) {
            double v = ic[c] >= 0 ? values[ic[c]] : 255.0;
            const PlyType t = ic[c] >= 0 ? e.properties[ic[c]].type : PlyType::UInt8;
            if (t == PlyType::Float32 || t == PlyType::Float64) v *= 255.0;  // colours stored in [0, 1]
            mesh.C(i, c) = static_cast<std::uint8_t>(std::lround(std::min(255.0, std::max(0.0, v))));
          }
        }
      }
      have_vertices = true;
    } else if (e.name == "face") {
      int index_property = -1;
      for (int k = 0; k < static_cast<int>(e.properties.size()); ++k)
        if (e.properties[k].is_list &&
            (e.properties[k].name == "vertex_indices" || e.properties[k].name == "vertex_index"))
          index_property = k;
      if (index_property < 0) throw InputError(file + ": face element lacks a vertex_indices list");
      mesh.F.resize(e.count, 3);
      for (long long f = 0; f < e.count; ++f) {
        body.set_context("face", f, e.count);
        for (int k = 0; k < static_cast<int>(e.properties.size()); ++k) {
          const PlyProperty& p = e.properties[k];
          if (!p.is_list) { body.read(p.type, p.name.c_str()); continue; }
          const auto n = list_length(body.read(p.count_type, p.name.c_str()), file);
          if (k == index_property && n != 3)
            throw InputError(file + ": face " + std::to_string(f) + " has " + std::to_string(n) +
                             " vertices; only triangle meshes are supported");
          for (long long j = 0; j < n; ++j) {
            const double v = body.read(p.type, p.name.c_str());
            if (k == index_property) {
              if (v < 0 || v >= static_cast<double>(mesh.V.rows()))
                throw InputError(file + ": face " + std::to_string(f) + " refers to vertex " +
                                 std::to_string(static_cast<long long>(v)) + ", but the mesh has " +
                                 std::to_string(mesh.V.rows()) + " vertices");
              mesh.F(f, j) = static_cast<int>(v);
            }
          }
        }
      }
    } else {
      // Any other element (edges, materials, ...) is read past and ignored.
      for (long long i = 0; i < e.count; ++i) {
        body.set_context(e.name.c_str(), i, e.count);
        for (const PlyProperty& p : e.properties) {
          const long long n = p.is_list ? list_length(body.read(p.count_type, p.name.c_str()), file) : 1;
          for (long long j = 0; j < n; ++j) body.read(p.type, p.name.c_str());
        }
      }
    }
  }
  if (!have_vertices) throw InputError(file + ": PLY file has no vertex element");
  return mesh;
}

Mesh read_ply(const std::filesystem::path& path) { return parse_ply(read_file_bytes(path), path.string()); }

void write_ply(const std::filesystem::path& path, const Mesh& mesh, const PlyWriteOptions& options) {
  const bool colours = options.colours && mesh.has_colours();
  for (const auto& [name, values] : options.scalars)
    if (values.size() != mesh.V.rows())
      throw std::invalid_argument("write_ply: scalar field '" + name + "' has " + std::to_string(values.size()) +
                                  " values for " + std::to_string(mesh.V.rows()) + " vertices");
  write_file_atomically(path, [&](std::ostream& out) {
    const char* coord = options.double_precision ? "double" : "float";
    out << "ply\nformat " << (options.binary ? "binary_little_endian" : "ascii") << " 1.0\n"
        << "comment written by ledvae\n"
        << "element vertex " << mesh.V.rows() << "\n"
        << "property " << coord << " x\nproperty " << coord << " y\nproperty " << coord << " z\n";
    if (colours) out << "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n";
    for (const auto& s : options.scalars) out << "property float " << s.first << "\n";
    out << "element face " << mesh.F.rows() << "\nproperty list uchar int vertex_indices\nend_header\n";
    if (options.binary) {
      std::string buffer;
      auto put = [&buffer](const auto& value) {
        buffer.append(reinterpret_cast<const char*>(&value), sizeof(value));
      };
      for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
        for (int c = 0; c < 3; ++c) {
          if (options.double_precision) put(mesh.V(i, c));
          else put(static_cast<float>(mesh.V(i, c)));
        }
        if (colours) for (int c = 0; c < 4; ++c) put(mesh.C(i, c));
        for (const auto& s : options.scalars) put(static_cast<float>(s.second[i]));
      }
      for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
        put(static_cast<std::uint8_t>(3));
        for (int c = 0; c < 3; ++c) put(static_cast<std::int32_t>(mesh.F(f, c)));
      }
      out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    } else {
      out.precision(options.double_precision ? 17 : 9);
      for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
        out << mesh.V(i, 0) << ' ' << mesh.V(i, 1) << ' ' << mesh.V(i, 2);
        if (colours) for (int c = 0; c < 4; ++c) out << ' ' << static_cast<int>(mesh.C(i, c));
        for (const auto& s : options.scalars) out << ' ' << static_cast<float>(s.second[i]);
        out << '\n';
      }
      for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
        out << "3 " << mesh.F(f, 0) << ' ' << mesh.F(f, 1) << ' ' << mesh.F(f, 2) << '\n';
    }
  });
}

}  // namespace ledvae
