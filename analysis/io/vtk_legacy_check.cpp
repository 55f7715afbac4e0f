#include "analysis/io/vtk_legacy_check.h"

#include <cctype>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "analysis/core/errors.h"

namespace ledvae {

namespace {

class LegacyWalker {
 public:
  LegacyWalker(const std::string& bytes, const std::string& file) : bytes_(bytes), file_(file) {}

  void run() {
    for (int line = 0; line < 2; ++line) skip_line();  // "# vtk DataFile Version x.y", the title
    const std::string encoding = upper(word("the ASCII or BINARY line"));
    if (encoding != "ASCII" && encoding != "BINARY") fail("line 3 is '" + encoding + "', expected ASCII or BINARY");
    binary_ = encoding == "BINARY";
    if (upper(word("DATASET")) != "DATASET" || upper(word("the dataset type")) != "POLYDATA") fail("not a POLYDATA dataset");
    while (true) {
      skip_space();
      if (pos_ >= bytes_.size()) return;
      const std::string section = upper(word("a section"));  // VTK's reader matches keywords in any case
      if (section == "POINTS") {
        points_ = count("POINTS");
        const int size = type_size(word("the POINTS type"));
        values(3 * points_, size, "POINTS", false);
      } else if (section == "VERTICES" || section == "LINES" || section == "POLYGONS" || section == "TRIANGLE_STRIPS") {
        cells(section);
      } else if (section == "POINT_DATA" || section == "CELL_DATA" || section == "FIELD" || section == "METADATA") {
        return;  // the attribute sections: VTK's
      } else {
        fail("unknown section '" + section + "'");
      }
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw InputError(file_ + ": " + what + " (legacy VTK)"); }

  void skip_line() {
    while (pos_ < bytes_.size() && bytes_[pos_] != '\n') ++pos_;
    if (pos_ < bytes_.size()) ++pos_;
  }
  void skip_space() {
    while (pos_ < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[pos_]))) ++pos_;
  }
  std::string word(const char* what) {
    skip_space();
    if (pos_ >= bytes_.size()) fail(std::string("the file ends where ") + what + " should be");
    const size_t start = pos_;
    while (pos_ < bytes_.size() && !std::isspace(static_cast<unsigned char>(bytes_[pos_]))) ++pos_;
    return bytes_.substr(start, pos_ - start);
  }
  long long count(const std::string& section) {
    const std::string w = word("a count");
    if (w.empty() || w.size() > 15 || w.find_first_not_of("0123456789") != std::string::npos)
      fail(section + ": count '" + w + "' is not a non-negative integer");
    return std::stoll(w);
  }
  static std::string upper(std::string w) {
    for (char& c : w) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return w;
  }
  static int type_size(const std::string& given) {
    std::string type = given;
    for (char& c : type) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (type == "float" || type == "int" || type == "unsigned_int") return 4;
    if (type == "double" || type == "long" || type == "unsigned_long" || type == "vtktypeint64" || type == "vtkidtype") return 8;
    if (type == "short" || type == "unsigned_short") return 2;
    if (type == "char" || type == "unsigned_char" || type == "bit") return 1;
    return 0;
  }
  // n values of `size` bytes (binary) or n numbers (ASCII); with `indices`, each read as an integer.
  // Binary data starts after the one newline that ends the keyword line.
  void values(long long n, int size, const std::string& section, bool indices) {
    if (size == 0) fail(section + ": unknown data type");
    if (binary_) {
      if (pos_ < bytes_.size() && bytes_[pos_] == '\r') ++pos_;
      if (pos_ < bytes_.size() && bytes_[pos_] == '\n') ++pos_;
      const unsigned long long available = bytes_.size() - pos_;
      if (static_cast<unsigned long long>(n) > available / static_cast<unsigned long long>(size))
        fail(section + ": " + std::to_string(n) + " values declared, the file ends first");
      if (indices) read_binary_indices(n, size);
      pos_ += static_cast<size_t>(n) * static_cast<size_t>(size);
      return;
    }
    for (long long i = 0; i < n; ++i) {
      const std::string w = word((section + " values").c_str());
      char* end = nullptr;
      const double v = std::strtod(w.c_str(), &end);
      if (end != w.c_str() + w.size()) fail(section + ": value " + std::to_string(i) + " '" + w + "' is not a number");
      if (indices) index_values_.push_back(v);
    }
  }
  void read_binary_indices(long long n, int size) {
    for (long long i = 0; i < n; ++i) {
      std::uint64_t v = 0;
      for (int b = 0; b < size; ++b) v = (v << 8) | static_cast<unsigned char>(bytes_[pos_ + static_cast<size_t>(i * size + b)]);
      const double signed_value = size == 4 ? static_cast<double>(static_cast<std::int32_t>(v))
                                            : static_cast<double>(static_cast<std::int64_t>(v));
      index_values_.push_back(signed_value);
    }
  }
  // "SECTION n size": classic layout (size integers: per cell its point count, then its points) or
  // 5.1 (n offsets and size point ids after OFFSETS / CONNECTIVITY keywords).
  void cells(const std::string& section) {
    const long long n = count(section), size = count(section);
    const size_t mark = pos_;
    skip_space();
    const bool layout51 = pos_ + 7 <= bytes_.size() && upper(bytes_.substr(pos_, 7)) == "OFFSETS";
    pos_ = mark;
    index_values_.clear();
    if (layout51) {
      word("OFFSETS");
      values(n, type_size(word("the OFFSETS type")), section + " OFFSETS", true);
      const std::vector<double> offsets = index_values_;
      index_values_.clear();
      if (upper(word("CONNECTIVITY")) != "CONNECTIVITY") fail(section + ": OFFSETS without CONNECTIVITY");
      values(size, type_size(word("the CONNECTIVITY type")), section + " CONNECTIVITY", true);
      for (size_t i = 0; i < offsets.size(); ++i)
        if (!(offsets[i] >= 0 && offsets[i] <= static_cast<double>(size)) || (i > 0 && offsets[i] < offsets[i - 1]))
          fail(section + ": offset " + std::to_string(i) + " outside the connectivity");
      check_point_ids(section, 0);
      return;
    }
    values(size, 4, section, true);
    size_t at = 0;
    for (long long c = 0; c < n; ++c) {
      if (at >= index_values_.size()) fail(section + ": " + std::to_string(n) + " cells declared, " + std::to_string(c) + " given");
      const double k = index_values_[at++];
      if (!(k >= 0 && k <= static_cast<double>(index_values_.size() - at)))
        fail(section + ": cell " + std::to_string(c) + " claims " + std::to_string(k) + " points, more than remain");
      for (long long j = 0; j < static_cast<long long>(k); ++j) check_point_id(section, index_values_[at++]);
    }
    // VTK copies `size` integers as cells: a size beyond what the cells take sent it past its buffer (fuzzing).
    if (at != index_values_.size())
      fail(section + ": size " + std::to_string(size) + " declared, its " + std::to_string(n) + " cells take " + std::to_string(at));
  }
  void check_point_ids(const std::string& section, size_t from) {
    for (size_t i = from; i < index_values_.size(); ++i) check_point_id(section, index_values_[i]);
  }
  void check_point_id(const std::string& section, double id) const {
    if (!(id >= 0 && id < static_cast<double>(points_)))
      fail(section + ": point id " + std::to_string(id) + " is not one of the " + std::to_string(points_) + " points");
  }

  const std::string& bytes_;
  const std::string& file_;
  size_t pos_ = 0;
  bool binary_ = false;
  long long points_ = 0;
  std::vector<double> index_values_;
};

}  // namespace

void check_vtk_legacy_geometry(const std::string& bytes, const std::string& file) { LegacyWalker(bytes, file).run(); }

}  // namespace ledvae
