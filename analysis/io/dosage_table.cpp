#include "analysis/io/dosage_table.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>

#include "analysis/io/csv.h"
#include "analysis/core/errors.h"
#include "analysis/core/progress.h"

namespace ledvae {

DosageTable read_dosage_table(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open the genotype file");
  DosageTable t;
  t.file = file.string();
  std::string line;
  if (!std::getline(in, line)) throw InputError(t.file + ": empty file");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const CsvTable header = parse_csv(line + "\n", t.file);
  if (header.header.empty() || header.header[0] != "subject")
    throw InputError(t.file + ": line 1: the first column must be `subject`, then one column per variant");
  t.variants.assign(header.header.begin() + 1, header.header.end());
  const size_t v = t.variants.size();
  if (v == 0) throw InputError(t.file + ": no variant columns");
  long line_number = 1;
  const auto size = std::filesystem::file_size(file);
  t.values.reserve(static_cast<size_t>(size / 2) + v);  // at least two bytes ("0,") per dosage
  ProgressBar progress("reading genotypes", static_cast<long long>(size));
  while (std::getline(in, line)) {
    ++line_number;
    progress.advance(static_cast<long long>(line.size() + 1));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const char* p = line.data();
    const char* end = p + line.size();
    const char* comma = std::find(p, end, ',');
    t.subjects.emplace_back(p, comma);
    const size_t base = t.values.size();
    t.values.resize(base + v);
    float* row = t.values.data() + base;
    p = comma;
    for (size_t k = 0; k < v; ++k) {
      if (p >= end)
        throw InputError(t.file + ": line " + std::to_string(line_number) + ": " + std::to_string(k) + " dosages for " +
                         std::to_string(v) + " variants");
      ++p;  // the comma
      const char* cell_end = std::find(p, end, ',');
      if (cell_end == p || (cell_end - p == 2 && p[0] == 'N' && p[1] == 'A')) {
        row[k] = std::numeric_limits<float>::quiet_NaN();
        ++t.missing;
      } else {
        double value = 0;
        const auto r = std::from_chars(p, cell_end, value);
        if (r.ec != std::errc() || r.ptr != cell_end || !(value >= 0 && value <= 2))
          throw InputError(t.file + ": line " + std::to_string(line_number) + ", column '" + t.variants[k] +
                           "': expected a dosage in [0, 2], found '" + std::string(p, cell_end) + "'");
        row[k] = static_cast<float>(value);
      }
      p = cell_end;
    }
    if (p != end)
      throw InputError(t.file + ": line " + std::to_string(line_number) + ": more cells than the " + std::to_string(v + 1) + " header columns");
  }
  progress.finish();
  t.values.shrink_to_fit();
  return t;
}

Eigen::MatrixXd DosageTable::columns(const std::vector<size_t>& rows, size_t first, size_t count) const {
  const size_t v = variants.size();
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(count));
  for (size_t r = 0; r < rows.size(); ++r) {
    const float* row = values.data() + rows[r] * v + first;
    for (size_t k = 0; k < count; ++k) m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(k)) = row[k];
  }
  return m;
}

}  // namespace ledvae
