#include "analysis/io/plink_bed.h"

#include <array>
#include <charconv>
#include <cmath>
#include <limits>

#include "analysis/core/errors.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

// Whitespace-separated fields of one line.
std::vector<std::string> fields_of(const std::string& line) {
  std::vector<std::string> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

// The fields of one line, which must number `expected` (`layout` names them); empty for a blank line.
std::vector<std::string> checked_fields(const std::string& line, const std::string& where, const char* kind, size_t expected,
                                        const char* layout) {
  std::vector<std::string> f = fields_of(line);
  if (!f.empty() && f.size() != expected)
    throw InputError(where + ": " + std::to_string(f.size()) + " fields; a " + kind + " line has " + std::to_string(expected) + " (" + layout + ")");
  return f;
}

std::vector<SampleId> read_fam(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot open the PLINK .fam file");
  std::vector<SampleId> out;
  std::string line;
  long number = 0;
  while (std::getline(in, line)) {
    const std::vector<std::string> f =
        checked_fields(line, file.string() + ": line " + std::to_string(++number), ".fam", 6, "FID IID father mother sex phenotype");
    if (!f.empty()) out.push_back({f[0], f[1]});
  }
  if (out.empty()) throw InputError(file.string() + ": no samples");
  return out;
}

VariantInfo bim_variant(const std::vector<std::string>& f, const std::string& where) {
  VariantInfo v;
  v.chrom = f[0];
  v.id = f[1];
  const auto r = std::from_chars(f[3].data(), f[3].data() + f[3].size(), v.pos);
  if (r.ec != std::errc() || r.ptr != f[3].data() + f[3].size() || v.pos < 0)
    throw InputError(where + ": position '" + f[3] + "' is not a non-negative integer");
  v.alt = f[4];  // A1, counted
  v.ref = f[5];
  return v;
}

// Non-blank lines of a text file, counted without keeping them.
std::size_t count_lines(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot open the PLINK .bim file");
  std::size_t n = 0;
  std::string line;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) ++n;
  return n;
}

std::array<std::array<float, 4>, 256> make_byte_table() {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float code[4] = {2.0f, nan, 1.0f, 0.0f};  // 00 hom A1, 01 missing, 10 het, 11 hom A2
  std::array<std::array<float, 4>, 256> t{};
  for (int b = 0; b < 256; ++b)
    for (int k = 0; k < 4; ++k) t[static_cast<size_t>(b)][static_cast<size_t>(k)] = code[(b >> (2 * k)) & 3];
  return t;
}

}  // namespace

const float* bed_byte_dosages(std::uint8_t byte) {
  static const std::array<std::array<float, 4>, 256> table = make_byte_table();
  return table[byte].data();
}

PlinkBedSource::PlinkBedSource(const fs::path& prefix) {
  const fs::path bed = fs::path(prefix.string() + ".bed"), bim = fs::path(prefix.string() + ".bim"),
                 fam = fs::path(prefix.string() + ".fam");
  bed_file_ = bed.string();
  samples_ = read_fam(fam);
  bim_file_ = bim.string();
  variant_count_ = count_lines(bim);  // the .bim is read a block at a time, as the .bed
  bim_.open(bim);
  bed_.open(bed, std::ios::binary);
  if (!bed_) throw InputError(bed_file_ + ": cannot open the PLINK .bed file");
  unsigned char magic[3] = {0, 0, 0};
  bed_.read(reinterpret_cast<char*>(magic), 3);
  if (bed_.gcount() != 3 || magic[0] != 0x6c || magic[1] != 0x1b)
    throw InputError(bed_file_ + ": not a PLINK 1 .bed file (its first two bytes are not 0x6c 0x1b)");
  if (magic[2] != 0x01)
    throw InputError(bed_file_ + ": individual-major .bed (mode byte " + std::to_string(magic[2]) +
                     "); only SNP-major files are read: convert with plink --make-bed");
  bytes_per_variant_ = (samples_.size() + 3) / 4;
  const std::uintmax_t expected = 3 + static_cast<std::uintmax_t>(bytes_per_variant_) * variant_count_;
  const std::uintmax_t size = fs::file_size(bed);
  if (size != expected)
    throw InputError(bed_file_ + ": " + std::to_string(size) + " bytes, but " + std::to_string(variant_count_) + " variants (" +
                     bim.string() + ") x " + std::to_string(samples_.size()) + " samples (" + fam.string() + ") need " +
                     std::to_string(expected));
}

bool PlinkBedSource::next_block(std::size_t max_variants, GenotypeBlock& block) {
  const std::size_t count = std::min(max_variants, variant_count_ - next_);
  if (count == 0) return false;
  buffer_.resize(count * bytes_per_variant_);
  bed_.read(reinterpret_cast<char*>(buffer_.data()), static_cast<std::streamsize>(buffer_.size()));
  if (static_cast<std::size_t>(bed_.gcount()) != buffer_.size())
    throw InputError(bed_file_ + ": truncated in the block of variant " + std::to_string(next_ + 1));
  const Eigen::Index n = static_cast<Eigen::Index>(samples_.size());
  block.dosages.resize(n, static_cast<Eigen::Index>(count));
  block.variants.clear();
  std::string line;
  while (block.variants.size() < count && std::getline(bim_, line)) {
    const std::string where = bim_file_ + ": line " + std::to_string(++bim_line_);
    const std::vector<std::string> f = checked_fields(line, where, ".bim", 6, "CHROM ID cM POS A1 A2");
    if (!f.empty()) block.variants.push_back(bim_variant(f, where));
  }
  if (block.variants.size() != count) throw InputError(bim_file_ + ": changed while it was read");
  for (std::size_t v = 0; v < count; ++v) {
    const std::uint8_t* bytes = buffer_.data() + v * bytes_per_variant_;
    float* column = block.dosages.col(static_cast<Eigen::Index>(v)).data();
    const Eigen::Index whole = n / 4;
    for (Eigen::Index b = 0; b < whole; ++b) {
      const float* d = bed_byte_dosages(bytes[b]);
      column[4 * b] = d[0];
      column[4 * b + 1] = d[1];
      column[4 * b + 2] = d[2];
      column[4 * b + 3] = d[3];
    }
    for (Eigen::Index i = 4 * whole; i < n; ++i) column[i] = bed_byte_dosages(bytes[whole])[i - 4 * whole];
  }
  next_ += count;
  return true;
}

}  // namespace ledvae
