// Codes CSV: one row per subject, `subject,file,<region>_1..<region>_kappa` (mu), then
// optionally `<region>_1_sigma..`, then optionally `screening` (text: ok, unusual: ..., outlier ...),
// then `code_kind` when known (mu or eigenprojection, the same in every row); regions in latent order.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ledvae {

// What the codes are: a trained encoder's mu, or the exact local eigenprojections (zhat).
enum class CodeKind { Mu, Eigenprojection };
CodeKind parse_code_kind(const std::string& name);  // "mu" or "eigenprojection"; UsageError naming --codes
const char* code_kind_name(CodeKind kind);

struct Codes {
  std::vector<std::string> subjects, files;
  std::vector<std::string> regions;
  int kappa = 0;
  Eigen::MatrixXd mu;     // subjects x (regions * kappa)
  Eigen::MatrixXd sigma;  // empty or like mu
  std::vector<std::string> screening;  // empty, or per subject the text of the column `screening`
  std::optional<CodeKind> kind;        // the `code_kind` column; none when the file has none
};

std::vector<std::string> code_columns(const std::vector<std::string>& regions, int kappa, const std::string& suffix = "");
void write_codes_csv(const std::filesystem::path& path, const Codes& codes);
struct CsvTable;
// The `code_kind` column's value (none without the column); InputError naming the line where it changes
// or holds another name.
std::optional<CodeKind> code_kind_of(const CsvTable& table, const std::filesystem::path& path);
// Reads the mu columns for the given region layout; InputError naming the missing column or the cell.
Codes read_codes_csv(const std::filesystem::path& path, const std::vector<std::string>& regions, int kappa);

}  // namespace ledvae
