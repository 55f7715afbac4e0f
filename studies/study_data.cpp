#include "studies/study_data.h"

#include "analysis/io/codes.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"

namespace ledvae {

bool is_number(const std::string& cell) {
  if (cell.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  while (end && (*end == ' ' || *end == '\t')) ++end;
  return end != cell.c_str() && *end == '\0' && std::isfinite(v);
}

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string list_some(const std::vector<std::string>& names) {
  std::string text;
  for (size_t i = 0; i < names.size() && i < 10; ++i) text += (i ? ", " : "") + names[i];
  if (names.size() > 10) text += ", ... (" + std::to_string(names.size() - 10) + " more)";
  return text;
}

}  // namespace

std::vector<Block> blocks_from_column_names(const std::vector<std::string>& columns) {
  std::vector<Block> blocks;
  std::map<std::string, size_t> index;
  for (size_t c = 0; c < columns.size(); ++c) {
    const std::string& name = columns[c];
    const size_t underscore = name.rfind('_');
    std::string block = name;
    if (underscore != std::string::npos && underscore > 0 && underscore + 1 < name.size() &&
        std::all_of(name.begin() + static_cast<long>(underscore) + 1, name.end(), [](char ch) { return ch >= '0' && ch <= '9'; }))
      block = name.substr(0, underscore);
    auto it = index.find(block);
    if (it == index.end()) {
      it = index.emplace(block, blocks.size()).first;
      blocks.push_back({block, {}});
    }
    blocks[it->second].columns.push_back(static_cast<int>(c));
  }
  return blocks;
}

NumericTable read_numeric_table(const std::filesystem::path& file, const std::vector<std::string>& wanted,
                                bool require_subject) {
  const CsvTable csv = read_csv(file);
  NumericTable t;
  t.file = file.string();
  const int subject = require_subject ? csv.column("subject") : csv.find_column("subject");
  if (csv.rows.empty()) throw InputError(t.file + ": no data rows");
  std::vector<int> used;
  if (wanted.empty()) {
    for (size_t c = 0; c < csv.header.size(); ++c) {
      const std::string& name = csv.header[c];
      if (static_cast<int>(c) == subject) continue;
      if (name == "file" || ends_with(name, "_sigma") || !is_number(csv.rows[0][c])) {
        t.skipped.push_back(name);
        continue;
      }
      used.push_back(static_cast<int>(c));
    }
    if (used.empty()) throw InputError(t.file + ": no numeric columns");
  } else {
    for (const std::string& name : wanted) used.push_back(csv.column(name));
  }
  t.values.resize(static_cast<Eigen::Index>(csv.rows.size()), static_cast<Eigen::Index>(used.size()));
  for (int c : used) t.columns.push_back(csv.header[static_cast<size_t>(c)]);
  std::set<std::string> seen;
  for (size_t r = 0; r < csv.rows.size(); ++r) {
    const std::string id = subject >= 0 ? csv.rows[r][static_cast<size_t>(subject)] : "row " + std::to_string(csv.line_numbers[r]);
    if (!seen.insert(id).second)
      throw InputError(t.file + ": line " + std::to_string(csv.line_numbers[r]) + ": subject '" + id + "' appears twice");
    t.ids.push_back(id);
    for (size_t k = 0; k < used.size(); ++k) t.values(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(k)) = csv.number(r, used[k]);
  }
  t.blocks = blocks_from_column_names(t.columns);
  t.code_kind = code_kind_of(csv, file);
  return t;
}

std::vector<size_t> match_subjects(const CsvTable& subjects, const std::vector<std::string>& ids,
                                   const std::string& ids_file, bool allow_extra_subjects) {
  const int subject = subjects.column("subject");
  std::map<std::string, size_t> row_of;
  for (size_t r = 0; r < subjects.rows.size(); ++r) {
    const std::string& id = subjects.rows[r][static_cast<size_t>(subject)];
    if (!row_of.emplace(id, r).second)
      throw InputError(subjects.file + ": line " + std::to_string(subjects.line_numbers[r]) + ": subject '" + id + "' appears twice");
  }
  std::vector<size_t> rows;
  std::vector<std::string> missing;
  std::set<std::string> wanted(ids.begin(), ids.end());
  for (const std::string& id : ids) {
    const auto it = row_of.find(id);
    if (it == row_of.end()) missing.push_back(id);
    else rows.push_back(it->second);
  }
  if (!missing.empty())
    throw InputError(std::to_string(missing.size()) + " subject(s) of " + ids_file + " are not in " + subjects.file + ": " + list_some(missing));
  if (!allow_extra_subjects) {
    std::vector<std::string> extra;
    for (size_t r = 0; r < subjects.rows.size(); ++r)
      if (!wanted.count(subjects.rows[r][static_cast<size_t>(subject)])) extra.push_back(subjects.rows[r][static_cast<size_t>(subject)]);
    if (!extra.empty())
      throw InputError(std::to_string(extra.size()) + " subject(s) of " + subjects.file + " are not in " + ids_file + ": " +
                       list_some(extra) + " (encode them, or remove them from the subjects file)");
  }
  return rows;
}

CovariateDesign covariate_design(const CsvTable& subjects, const std::vector<size_t>& rows,
                                 const std::vector<std::string>& covariates) {
  CovariateDesign d;
  std::vector<Eigen::VectorXd> cols;
  for (const std::string& name : covariates) {
    const int c = subjects.column(name);
    bool numeric = true;
    for (size_t r : rows) {
      const std::string& cell = subjects.rows[r][static_cast<size_t>(c)];
      if (is_missing_cell(cell))
        throw InputError(subjects.file + ": line " + std::to_string(subjects.line_numbers[r]) + ", column '" + name +
                         "': missing value (every analysed subject needs one)");
      numeric = numeric && is_number(cell);
    }
    if (!numeric) {  // a numeric column with a stray word is a typo, not a factor with hundreds of levels
      size_t numbers = 0, first_word = rows.size();
      for (size_t i = 0; i < rows.size(); ++i) {
        if (is_number(subjects.rows[rows[i]][static_cast<size_t>(c)])) ++numbers;
        else if (first_word == rows.size()) first_word = i;
      }
      if (2 * numbers >= rows.size())
        throw InputError(subjects.file + ": line " + std::to_string(subjects.line_numbers[rows[first_word]]) + ", column '" + name +
                         "': '" + subjects.rows[rows[first_word]][static_cast<size_t>(c)] + "' is not a number, but " +
                         std::to_string(numbers) + " of the column's " + std::to_string(rows.size()) + " values are");
    }
    if (numeric) {
      Eigen::VectorXd v(static_cast<Eigen::Index>(rows.size()));
      for (size_t i = 0; i < rows.size(); ++i) v[static_cast<Eigen::Index>(i)] = subjects.number(rows[i], c);
      cols.push_back(v);
      d.names.push_back(name);
      continue;
    }
    std::set<std::string> levels;
    for (size_t r : rows) levels.insert(subjects.rows[r][static_cast<size_t>(c)]);
    if (levels.size() < 2) throw InputError(subjects.file + ", column '" + name + "': a covariate with a single level ('" + *levels.begin() + "')");
    for (auto level = std::next(levels.begin()); level != levels.end(); ++level) {
      Eigen::VectorXd v(static_cast<Eigen::Index>(rows.size()));
      for (size_t i = 0; i < rows.size(); ++i) v[static_cast<Eigen::Index>(i)] = subjects.rows[rows[i]][static_cast<size_t>(c)] == *level;
      cols.push_back(v);
      d.names.push_back(name + "=" + *level);
    }
  }
  d.columns.resize(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(cols.size()));
  for (size_t k = 0; k < cols.size(); ++k) d.columns.col(static_cast<Eigen::Index>(k)) = cols[k];
  return d;
}

void require_no_constant_columns(const NumericTable& table) {
  for (Eigen::Index c = 0; c < table.values.cols(); ++c)
    if (table.values.rows() > 0 && table.values.col(c).maxCoeff() == table.values.col(c).minCoeff())
      throw InputError(table.file + ", column '" + table.columns[static_cast<size_t>(c)] + "': constant (" +
                       format_number(table.values(0, c)) + " in every row), so it carries no information to test");
}

bool is_missing_cell(const std::string& cell) { return cell.empty() || cell == "NA" || cell == "NaN" || cell == "nan"; }

std::string format_number(double value) {
  if (std::isnan(value)) return "NA";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}

void write_csv_table(const std::filesystem::path& path, const std::vector<std::string>& header,
                     const std::vector<std::vector<std::string>>& rows) {
  write_file_atomically(path, [&](std::ostream& f) {
    for (size_t c = 0; c < header.size(); ++c) f << (c ? "," : "") << csv_escape(header[c]);
    f << "\n";
    for (const auto& row : rows) {
      for (size_t c = 0; c < row.size(); ++c) f << (c ? "," : "") << csv_escape(row[c]);
      f << "\n";
    }
  });
}

}  // namespace ledvae
