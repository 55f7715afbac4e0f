#include "analysis/io/csv.h"

#include <cmath>
#include <cstdlib>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"

namespace ledvae {

int CsvTable::find_column(const std::string& name) const {
  for (size_t c = 0; c < header.size(); ++c)
    if (header[c] == name) return static_cast<int>(c);
  return -1;
}

int CsvTable::column(const std::string& name) const {
  const int c = find_column(name);
  if (c >= 0) return c;
  std::string have;
  for (const auto& h : header) have += (have.empty() ? "" : ",") + h;
  throw InputError(file + ": no column '" + name + "' (columns: " + have + ")");
}

double CsvTable::number(size_t row, int column) const {
  const std::string& cell = rows[row][static_cast<size_t>(column)];
  const char* begin = cell.c_str();
  char* end = nullptr;
  const double value = std::strtod(begin, &end);
  while (end && (*end == ' ' || *end == '\t')) ++end;
  if (cell.empty() || end == begin || *end != '\0' || !std::isfinite(value))
    throw InputError(file + ": line " + std::to_string(line_numbers[row]) + ", column '" + header[column] +
                     "': expected a finite number, found '" + cell + "'");
  return value;
}

CsvTable parse_csv(const std::string& text, const std::string& name) {
  CsvTable table;
  table.file = name;
  std::vector<std::string> record;
  std::string field;
  long line = 1, record_line = 1;
  bool quoted = false, field_started = false, any = false;
  auto end_field = [&] {
    record.push_back(field);
    field.clear();
    field_started = false;
  };
  auto end_record = [&] {
    end_field();
    const bool blank = record.size() == 1 && record[0].empty();
    if (!blank) {
      if (table.header.empty() && !any) {
        table.header = record;
        any = true;
      } else {
        if (record.size() != table.header.size())
          throw InputError(name + ": line " + std::to_string(record_line) + ": " + std::to_string(record.size()) +
                           " fields, but the header has " + std::to_string(table.header.size()));
        table.rows.push_back(record);
        table.line_numbers.push_back(record_line);
      }
    }
    record.clear();
  };
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') { field += '"'; ++i; }
        else quoted = false;
      } else {
        if (c == '\n') ++line;
        field += c;
      }
    } else if (c == '"' && !field_started) {
      quoted = true;
      field_started = true;
    } else if (c == ',') {
      end_field();
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      end_record();
      ++line;
      record_line = line;
    } else {
      field += c;
      field_started = true;
    }
  }
  if (quoted) throw InputError(name + ": line " + std::to_string(record_line) + ": unterminated quoted field");
  if (!field.empty() || !record.empty()) end_record();
  if (table.header.empty()) throw InputError(name + ": empty CSV file (no header line)");
  // Trim surrounding spaces of header names.
  for (auto& h : table.header) {
    while (!h.empty() && (h.back() == ' ' || h.back() == '\t')) h.pop_back();
    while (!h.empty() && (h.front() == ' ' || h.front() == '\t')) h.erase(0, 1);
  }
  return table;
}

CsvTable read_csv(const std::filesystem::path& path) { return parse_csv(read_file_bytes(path), path.string()); }

std::string csv_escape(const std::string& field) {
  if (field.find_first_of(",\"\n\r") == std::string::npos) return field;
  std::string out = "\"";
  for (char c : field) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace ledvae
