#include "analysis/io/vcf_source.h"

#include <htslib/hts.h>
#include <htslib/vcf.h>

#include <cmath>
#include <cstdlib>
#include <limits>

#include "analysis/core/errors.h"

namespace ledvae {

struct VcfSource::Handles {
  htsFile* file = nullptr;
  bcf_hdr_t* header = nullptr;
  bcf1_t* record = nullptr;
  float* ds = nullptr;
  int ds_capacity = 0;
  int32_t* gt = nullptr;
  int gt_capacity = 0;
  ~Handles() {
    std::free(ds);
    std::free(gt);
    if (record) bcf_destroy(record);
    if (header) bcf_hdr_destroy(header);
    if (file) hts_close(file);
  }
};

namespace {

bool declares_format(const bcf_hdr_t* header, const char* tag) {
  const int id = bcf_hdr_id2int(header, BCF_DT_ID, tag);
  return id >= 0 && bcf_hdr_idinfo_exists(header, BCF_HL_FMT, id);
}

}  // namespace

VcfSource::VcfSource(const std::filesystem::path& file) : file_(file.string()), h_(std::make_unique<Handles>()) {
  hts_set_log_level(HTS_LOG_OFF);  // our errors name the file and the record; htslib's would be a second line
  if (!std::filesystem::is_regular_file(file)) throw InputError(file_ + ": no such file");
  h_->file = hts_open(file_.c_str(), "r");
  if (!h_->file) throw InputError(file_ + ": cannot open as VCF or BCF");
  const htsFormat* f = hts_get_format(h_->file);
  if (f->format != vcf && f->format != bcf) {
    char* description = hts_format_description(f);  // malloc'd by htslib: the caller frees it (found by fuzzing: a leak per refusal)
    const std::string read_as = description ? description : "an unknown format";
    std::free(description);
    throw InputError(file_ + ": neither VCF nor BCF (htslib reads it as " + read_as + ")");
  }
  h_->header = bcf_hdr_read(h_->file);
  if (!h_->header) throw InputError(file_ + ": the VCF header cannot be parsed");
  const int n = bcf_hdr_nsamples(h_->header);
  if (n <= 0) throw InputError(file_ + ": no samples (a sites-only VCF has no genotypes)");
  for (int i = 0; i < n; ++i) samples_.push_back({"", h_->header->samples[i]});
  use_ds_ = declares_format(h_->header, "DS");
  if (!use_ds_ && !declares_format(h_->header, "GT"))
    throw InputError(file_ + ": the header declares neither FORMAT/DS nor FORMAT/GT, so there are no dosages to read");
  h_->record = bcf_init();
}

VcfSource::~VcfSource() = default;

bool VcfSource::next_block(std::size_t max_variants, GenotypeBlock& block) {
  const Eigen::Index n = static_cast<Eigen::Index>(samples_.size());
  block.variants.clear();
  block.dosages.resize(n, static_cast<Eigen::Index>(max_variants));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  while (!done_ && block.variants.size() < max_variants) {
    const int status = bcf_read(h_->file, h_->header, h_->record);
    if (status == -1) {
      done_ = true;
      break;
    }
    if (status < -1 || h_->record->errcode)
      throw InputError(file_ + ": malformed record after " + std::to_string(records_) + " records (htslib error " +
                       std::to_string(status < -1 ? status : h_->record->errcode) + ")");
    ++records_;
    bcf1_t* r = h_->record;
    if (bcf_unpack(r, BCF_UN_ALL) < 0) throw InputError(file_ + ": record " + std::to_string(records_) + " cannot be unpacked");
    if (r->n_allele == 0 || r->n_sample != static_cast<uint32_t>(samples_.size()))
      throw InputError(file_ + ": record " + std::to_string(records_) + " is incomplete (" + std::to_string(r->n_sample) + " of " +
                       std::to_string(samples_.size()) + " samples, " + std::to_string(r->n_allele) + " alleles)");
    if (r->n_allele != 2) {
      ++multiallelic_;
      continue;
    }
    const std::string where = file_ + ": record " + std::to_string(records_) + " (" + bcf_seqname(h_->header, r) + ":" +
                              std::to_string(r->pos + 1) + ")";
    const Eigen::Index column = static_cast<Eigen::Index>(block.variants.size());
    float* d = block.dosages.col(column).data();
    bool read = false;
    if (use_ds_) {
      const int got = bcf_get_format_float(h_->header, r, "DS", &h_->ds, &h_->ds_capacity);
      if (got >= n) {
        const int per_sample = got / static_cast<int>(n);
        for (Eigen::Index i = 0; i < n; ++i) {
          const float v = h_->ds[i * per_sample];
          if (bcf_float_is_missing(v) || bcf_float_is_vector_end(v)) d[i] = nan;
          else if (!(v >= 0 && v <= 2)) throw InputError(where + ": DS " + std::to_string(v) + " of sample " + samples_[static_cast<size_t>(i)].iid + " is outside [0, 2]");
          else d[i] = v;
        }
        read = true;
      }
    }
    if (!read) {
      const int got = bcf_get_genotypes(h_->header, r, &h_->gt, &h_->gt_capacity);
      if (got < n) throw InputError(where + ": neither DS nor GT values");
      const int ploidy = got / static_cast<int>(n);
      for (Eigen::Index i = 0; i < n; ++i) {
        const int32_t* call = h_->gt + i * ploidy;
        float alt = 0;
        bool missing = false;
        int alleles = 0;
        for (int k = 0; k < ploidy; ++k) {
          if (call[k] == bcf_int32_vector_end) break;
          if (bcf_gt_is_missing(call[k])) {
            missing = true;
            break;
          }
          ++alleles;
          alt += bcf_gt_allele(call[k]) != 0 ? 1.0f : 0.0f;
        }
        d[i] = missing || alleles == 0 ? nan : alt;  // a haploid call counts 0 or 1, as plink2 codes males on X
      }
    }
    VariantInfo info;
    info.chrom = bcf_seqname(h_->header, r);
    info.pos = r->pos + 1;
    info.id = r->d.id ? r->d.id : ".";
    info.ref = r->d.allele[0];
    info.alt = r->d.allele[1];
    block.variants.push_back(std::move(info));
  }
  block.dosages.conservativeResize(n, static_cast<Eigen::Index>(block.variants.size()));
  return !block.variants.empty();
}

}  // namespace ledvae
