// open_genotypes, and the dosage CSV (dosage_table.h) as a GenotypeSource.
#include <algorithm>
#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/io/dosage_table.h"
#include "analysis/io/genotype_source.h"
#include "analysis/io/plink_bed.h"
#include "analysis/io/vcf_source.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

// A small study's dosages, read whole (variants have IDs only: CHROM ".", POS 0, no alleles).
class DosageCsvSource : public GenotypeSource {
 public:
  explicit DosageCsvSource(const fs::path& file) : table_(read_dosage_table(file)) {
    for (const std::string& s : table_.subjects) samples_.push_back({"", s});
  }
  const std::string& file() const override { return table_.file; }
  const std::string& format() const override { return format_; }
  const std::vector<SampleId>& samples() const override { return samples_; }
  bool next_block(std::size_t max_variants, GenotypeBlock& block) override {
    const std::size_t count = std::min(max_variants, table_.variants.size() - next_);
    if (count == 0) return false;
    const std::size_t n = table_.subjects.size(), v = table_.variants.size();
    block.dosages.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(count));
    block.variants.clear();
    for (std::size_t k = 0; k < count; ++k) {
      block.variants.push_back({".", 0, table_.variants[next_ + k], ".", "."});
      for (std::size_t i = 0; i < n; ++i)
        block.dosages(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = table_.values[i * v + next_ + k];
    }
    next_ += count;
    return true;
  }

 private:
  DosageTable table_;
  std::vector<SampleId> samples_;
  std::string format_ = "dosage-csv";
  std::size_t next_ = 0;
};

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

}  // namespace

std::unique_ptr<GenotypeSource> open_genotypes(const fs::path& path) {
  std::string text = path.string();
  std::string lower = text;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ends_with(lower, ".vcf") || ends_with(lower, ".vcf.gz") || ends_with(lower, ".vcf.bgz") || ends_with(lower, ".bcf"))
    return std::make_unique<VcfSource>(path);
  if (ends_with(lower, ".csv")) return std::make_unique<DosageCsvSource>(path);
  if (ends_with(lower, ".bed") || ends_with(lower, ".bim") || ends_with(lower, ".fam")) text.resize(text.size() - 4);
  if (fs::exists(text + ".bed") || fs::exists(text + ".bim") || fs::exists(text + ".fam")) return std::make_unique<PlinkBedSource>(text);
  throw UsageError("genotypes '" + path.string() + "': expected a PLINK prefix (with .bed/.bim/.fam), a .vcf, .vcf.gz or .bcf file, or a .csv of dosages");
}

}  // namespace ledvae
