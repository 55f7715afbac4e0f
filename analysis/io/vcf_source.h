// VCF / BCF genotypes through htslib (.vcf, .vcf.gz, .bcf): the dosage of the ALT allele from FORMAT/DS
// when the header declares it, else from FORMAT/GT (the count of ALT alleles; missing when any allele of
// the call is). Records with more than one ALT allele are skipped and counted.
#pragma once
#include "analysis/io/genotype_source.h"

namespace ledvae {

class VcfSource : public GenotypeSource {
 public:
  // InputError naming the file when it cannot be opened or parsed, has no samples, or declares neither
  // FORMAT/DS nor FORMAT/GT.
  explicit VcfSource(const std::filesystem::path& file);
  ~VcfSource() override;
  VcfSource(const VcfSource&) = delete;
  VcfSource& operator=(const VcfSource&) = delete;
  const std::string& file() const override { return file_; }
  const std::string& format() const override { return format_; }
  const std::vector<SampleId>& samples() const override { return samples_; }
  bool next_block(std::size_t max_variants, GenotypeBlock& block) override;
  long long skipped_multiallelic() const override { return multiallelic_; }
  bool uses_dosage_field() const { return use_ds_; }

 private:
  struct Handles;
  std::string file_, format_ = "vcf";
  std::vector<SampleId> samples_;
  std::unique_ptr<Handles> h_;
  bool use_ds_ = false, done_ = false;
  long long records_ = 0, multiallelic_ = 0;
};

}  // namespace ledvae
