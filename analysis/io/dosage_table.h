// A genotype dosage table: CSV with a `subject` column first, then one column per variant holding
// additive dosages (0/1/2 or imputed values in [0, 2]); empty or NA cells are missing. Read in one
// streaming pass into float storage (subjects x variants), so 100,000 variants x 2,000 subjects take
// 0.8 GB rather than the text's strings.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace ledvae {

struct DosageTable {
  std::string file;
  std::vector<std::string> subjects;
  std::vector<std::string> variants;
  std::vector<float> values;  // row-major subjects x variants, NaN where missing
  long long missing = 0;

  // Variants [first, first + count) of the given subject rows as double (subjects x count).
  Eigen::MatrixXd columns(const std::vector<size_t>& rows, size_t first, size_t count) const;
};

// InputError naming the line and column of a malformed cell, a short row or a dosage outside [0, 2].
DosageTable read_dosage_table(const std::filesystem::path& file);

}  // namespace ledvae
