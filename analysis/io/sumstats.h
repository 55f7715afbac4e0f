// GWAS summary-statistics files as plink2 --glm writes them: tab-separated, a header line starting with
// #CHROM, one line per variant; plain text or BGZF (gzip-compatible, tabix-indexable) through htslib.
// Columns: #CHROM POS ID REF ALT A1 A1_FREQ OBS_CT CANCOR F_STAT DF1 DF2 P LOG10_P (LOG10_P is
// -log10 P, plink2's name for it).
#pragma once
#include <filesystem>
#include <memory>
#include <string>

namespace ledvae {

extern const char* const kSumstatsHeader;

// "3.21e-08"; below the smallest double it is printed from -log10 P ("4.5e-412").
std::string format_p_value(double minus_log10_p);

class SumstatsWriter {
 public:
  // Creates `path` (BGZF when `gzip`); InputError naming it if it cannot be written.
  SumstatsWriter(const std::filesystem::path& path, bool gzip);
  ~SumstatsWriter();
  SumstatsWriter(const SumstatsWriter&) = delete;
  SumstatsWriter& operator=(const SumstatsWriter&) = delete;
  void write(const std::string& text);
  void close();  // flushes; InputError if that fails

 private:
  struct Handle;
  std::string path_;
  std::unique_ptr<Handle> h_;
};

// A whole summary-statistics file (plain or gzip/BGZF) as text, for tests and tools.
std::string read_sumstats_text(const std::filesystem::path& path);

}  // namespace ledvae
