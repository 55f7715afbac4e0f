// Minimal RFC 4180 CSV reading (quoted fields, "" escapes, CRLF) with 1-based line numbers kept per
// row so that errors can name the line; and a column lookup that names the file when a column is absent.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace ledvae {

struct CsvTable {
  std::string file;                         // for error messages
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<long> line_numbers;           // line of each row in the file

  // Index of a header column; InputError naming the file and the columns it has when absent.
  int column(const std::string& name) const;
  int find_column(const std::string& name) const;  // -1 when absent
  // Parses a cell as a number; InputError naming file, line and column otherwise.
  double number(size_t row, int column) const;
};

CsvTable read_csv(const std::filesystem::path& path);
CsvTable parse_csv(const std::string& text, const std::string& name_for_errors);
std::string csv_escape(const std::string& field);

}  // namespace ledvae
