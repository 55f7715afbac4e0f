// Genotypes streamed in blocks of variants: per variant CHROM, POS, ID, REF, ALT, and a subjects x
// variants block of additive dosages counting the ALT allele (A1, as plink2 --glm counts it), NaN where
// the call is missing. Readers: PLINK 1 .bed/.bim/.fam (plink_bed.h), VCF/BCF (vcf_source.h), the
// dosage CSV (dosage_table.h); open_genotypes picks one.
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace ledvae {

struct VariantInfo {
  std::string chrom;
  long long pos = 0;  // 1-based; 0 when the file has no positions (the dosage CSV)
  std::string id, ref, alt;
};

struct SampleId {
  std::string fid, iid;  // fid empty where the format has none (VCF, CSV)
};

struct GenotypeBlock {
  std::vector<VariantInfo> variants;
  Eigen::MatrixXf dosages;  // samples x variants.size(), ALT counts in [0, 2], NaN missing
};

class GenotypeSource {
 public:
  virtual ~GenotypeSource() = default;
  virtual const std::string& file() const = 0;     // what error messages name
  virtual const std::string& format() const = 0;   // "plink-bed", "vcf" or "dosage-csv"
  virtual const std::vector<SampleId>& samples() const = 0;
  // Up to `max_variants` further variants into `block` (resized); false once the input is exhausted.
  // InputError naming the file and the variant (or record) for anything malformed or truncated.
  virtual bool next_block(std::size_t max_variants, GenotypeBlock& block) = 0;
  // Variants skipped by the reader itself (VCF records with more than one ALT allele).
  virtual long long skipped_multiallelic() const { return 0; }
};

// `path`: a PLINK prefix (path.bed/.bim/.fam exist, or path ends in .bed), a .vcf, .vcf.gz or .bcf
// file, or a .csv dosage table. UsageError for a path that is none of these.
std::unique_ptr<GenotypeSource> open_genotypes(const std::filesystem::path& path);

}  // namespace ledvae
