// PLINK 1 binary genotypes: .fam (FID IID father mother sex phenotype), .bim (CHROM ID cM POS A1 A2)
// and .bed (magic 0x6c 0x1b, 0x01 = SNP-major, then per variant ceil(samples / 4) bytes, 2 bits per
// sample, low bits first: 00 hom A1, 01 missing, 10 het, 11 hom A2). A1 (.bim column 5) is ALT and is
// counted, A2 is REF, as plink2 reads a .bed. The .bim and the .bed are both read a block at a time.
#pragma once
#include <cstdint>
#include <fstream>

#include "analysis/io/genotype_source.h"

namespace ledvae {

class PlinkBedSource : public GenotypeSource {
 public:
  // `prefix`: the path without .bed/.bim/.fam. InputError naming the file for a missing or malformed
  // .fam/.bim line, a .bed without the magic bytes, in individual-major order, or whose size is not
  // 3 + variants x ceil(samples / 4).
  explicit PlinkBedSource(const std::filesystem::path& prefix);
  const std::string& file() const override { return bed_file_; }
  const std::string& format() const override { return format_; }
  const std::vector<SampleId>& samples() const override { return samples_; }
  bool next_block(std::size_t max_variants, GenotypeBlock& block) override;
  std::size_t variant_count() const { return variant_count_; }

 private:
  std::string bed_file_, format_ = "plink-bed";
  std::vector<SampleId> samples_;
  std::string bim_file_;
  std::ifstream bed_, bim_;
  std::size_t variant_count_ = 0, next_ = 0, bytes_per_variant_ = 0;
  long bim_line_ = 0;
  std::vector<std::uint8_t> buffer_;
};

// The four dosages packed in one .bed byte (ALT counts; NaN for missing), for every byte value.
const float* bed_byte_dosages(std::uint8_t byte);

}  // namespace ledvae
