#include "analysis/io/codes.h"

#include "analysis/io/csv.h"
#include "analysis/core/enum_names.h"
#include "analysis/core/errors.h"
#include "analysis/core/files.h"

namespace ledvae {

std::vector<std::string> code_columns(const std::vector<std::string>& regions, int kappa, const std::string& suffix) {
  std::vector<std::string> out;
  for (const auto& r : regions)
    for (int k = 1; k <= kappa; ++k) out.push_back(r + "_" + std::to_string(k) + suffix);
  return out;
}

void write_codes_csv(const std::filesystem::path& path, const Codes& c) {
  const bool with_sigma = c.sigma.size() > 0;
  write_file_atomically(path, [&](std::ostream& out) {
    out << "subject,file";
    for (const auto& name : code_columns(c.regions, c.kappa)) out << ',' << name;
    if (with_sigma)
      for (const auto& name : code_columns(c.regions, c.kappa, "_sigma")) out << ',' << name;
    if (!c.screening.empty()) out << ",screening";
    if (c.kind) out << ",code_kind";
    out << '\n';
    out.precision(9);
    for (Eigen::Index s = 0; s < c.mu.rows(); ++s) {
      out << csv_escape(c.subjects[s]) << ',' << csv_escape(c.files[s]);
      for (Eigen::Index j = 0; j < c.mu.cols(); ++j) out << ',' << c.mu(s, j);
      if (with_sigma)
        for (Eigen::Index j = 0; j < c.sigma.cols(); ++j) out << ',' << c.sigma(s, j);
      if (!c.screening.empty()) out << ',' << csv_escape(c.screening[static_cast<size_t>(s)]);
      if (c.kind) out << ',' << code_kind_name(*c.kind);
      out << '\n';
    }
  });
}

constexpr EnumName<CodeKind> kCodeKindNames[] = {{CodeKind::Eigenprojection, "eigenprojection"}, {CodeKind::Mu, "mu"}};

CodeKind parse_code_kind(const std::string& name) { return parse_enum(kCodeKindNames, name, "--codes"); }
const char* code_kind_name(CodeKind kind) { return enum_name(kCodeKindNames, kind); }

std::optional<CodeKind> code_kind_of(const CsvTable& table, const std::filesystem::path& path) {
  const int column = table.find_column("code_kind");
  if (column < 0 || table.rows.empty()) return std::nullopt;
  const std::string kind = table.rows[0][static_cast<size_t>(column)];
  for (size_t r = 1; r < table.rows.size(); ++r)
    if (table.rows[r][static_cast<size_t>(column)] != kind)
      throw InputError(path.string() + ": line " + std::to_string(r + 2) + ": code_kind '" + table.rows[r][static_cast<size_t>(column)] +
                       "' differs from line 2's '" + kind + "' (codes of two kinds in one file)");
  if (const std::optional<CodeKind> known = find_enum(kCodeKindNames, kind)) return known;
  throw InputError(path.string() + ": line 2: code_kind '" + kind + "' is neither eigenprojection nor mu");
}

Codes read_codes_csv(const std::filesystem::path& path, const std::vector<std::string>& regions, int kappa) {
  const CsvTable t = read_csv(path);
  Codes c;
  c.regions = regions;
  c.kappa = kappa;
  const int subject = t.column("subject");
  const int file = t.find_column("file");
  std::vector<int> columns;
  for (const auto& name : code_columns(regions, kappa)) columns.push_back(t.column(name));
  c.mu.resize(static_cast<Eigen::Index>(t.rows.size()), static_cast<Eigen::Index>(columns.size()));
  for (size_t r = 0; r < t.rows.size(); ++r) {
    c.subjects.push_back(t.rows[r][subject]);
    c.files.push_back(file >= 0 ? t.rows[r][file] : "");
    for (size_t j = 0; j < columns.size(); ++j) c.mu(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(j)) = t.number(r, columns[j]);
  }
  if (t.rows.empty()) throw InputError(path.string() + ": no codes");
  c.kind = code_kind_of(t, path);
  return c;
}

}  // namespace ledvae
