// Tables the studies read: codes-style CSVs (an id column, numeric columns grouped into blocks by their
// `<block>_<k>` names) joined with a subjects CSV by subject id, and design matrices built from it.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "analysis/io/codes.h"
#include "analysis/io/csv.h"

namespace ledvae {

struct Block {
  std::string name;
  std::vector<int> columns;  // indices into NumericTable::columns
};

struct NumericTable {
  std::string file;
  std::vector<std::string> ids;      // the `subject` column, else "row <line>"
  std::vector<std::string> columns;
  Eigen::MatrixXd values;            // rows x columns
  std::vector<Block> blocks;
  std::vector<std::string> skipped;  // columns left out (not numeric, `file`, `*_sigma`)
  std::optional<CodeKind> code_kind; // a codes CSV's `code_kind` column, else none
};

// Columns named `<block>_<k>` (k a positive integer) form blocks in order of first appearance; any
// other column is a block of its own.
std::vector<Block> blocks_from_column_names(const std::vector<std::string>& columns);

// `wanted` empty: every column whose first cell is numeric, except `subject`, `file` and `*_sigma`;
// otherwise exactly those columns (InputError naming a missing one). Every cell of a used column must
// be a finite number (InputError naming line and column). require_subject: the `subject` column must exist.
NumericTable read_numeric_table(const std::filesystem::path& file, const std::vector<std::string>& wanted,
                                bool require_subject);

// The rows of `subjects` (matched on its `subject` column) for every id, in id order. InputError saying
// how many and which ids are only in one of the two files (unless allow_extra_subjects), and on
// duplicate ids.
std::vector<size_t> match_subjects(const CsvTable& subjects, const std::vector<std::string>& ids,
                                   const std::string& ids_file, bool allow_extra_subjects = false);

// One or more columns of the subjects table for the given rows: numeric columns as they are, any other
// column dummy-coded (sorted levels, the first dropped). Empty or NA cells are InputError (line named),
// and so is a non-numeric cell in a column whose values are at least half numbers (a typo, not a factor).
struct CovariateDesign {
  Eigen::MatrixXd columns;
  std::vector<std::string> names;
};
CovariateDesign covariate_design(const CsvTable& subjects, const std::vector<size_t>& rows,
                                 const std::vector<std::string>& covariates);

// InputError naming the column if any column of `values` (rows given) is constant.
void require_no_constant_columns(const NumericTable& table);

bool is_missing_cell(const std::string& cell);  // empty, NA, NaN or nan
bool is_number(const std::string& cell);        // a finite number (trailing blanks allowed)
std::string format_number(double value);  // %.10g; NaN -> NA
void write_csv_table(const std::filesystem::path& path, const std::vector<std::string>& header,
                     const std::vector<std::vector<std::string>>& rows);

}  // namespace ledvae
