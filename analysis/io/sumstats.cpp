#include "analysis/io/sumstats.h"

#include <htslib/bgzf.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "analysis/core/errors.h"

namespace ledvae {

const char* const kSumstatsHeader = "#CHROM\tPOS\tID\tREF\tALT\tA1\tA1_FREQ\tOBS_CT\tCANCOR\tF_STAT\tDF1\tDF2\tP\tLOG10_P\n";

std::string format_p_value(double minus_log10_p) {
  char text[48];
  if (std::isnan(minus_log10_p)) return "NA";
  if (minus_log10_p < 300) {
    std::snprintf(text, sizeof text, "%.6g", std::pow(10.0, -minus_log10_p));
    return text;
  }
  if (std::isinf(minus_log10_p)) return "0";
  const double exponent = std::floor(-minus_log10_p);
  double mantissa = std::pow(10.0, -minus_log10_p - exponent);
  long e = static_cast<long>(exponent);
  if (mantissa >= 9.999995) {
    mantissa /= 10;
    ++e;
  }
  std::snprintf(text, sizeof text, "%.5fe%ld", mantissa, e);
  std::string s = text;  // trim trailing zeros of the mantissa, as %g does
  const size_t dot = s.find('.'), mark = s.find('e');
  size_t last = mark;
  while (last > dot + 1 && s[last - 1] == '0') --last;
  if (last == dot + 1) --last;
  return s.substr(0, last) + s.substr(mark);
}

struct SumstatsWriter::Handle {
  BGZF* bgzf = nullptr;
  std::ofstream plain;
};

SumstatsWriter::SumstatsWriter(const std::filesystem::path& path, bool gzip) : path_(path.string()), h_(std::make_unique<Handle>()) {
  if (gzip) {
    h_->bgzf = bgzf_open(path_.c_str(), "w6");
    if (!h_->bgzf) throw InputError(path_ + ": cannot be created");
  } else {
    h_->plain.open(path, std::ios::binary);
    if (!h_->plain) throw InputError(path_ + ": cannot be created");
  }
  write(kSumstatsHeader);
}

SumstatsWriter::~SumstatsWriter() {
  if (h_ && h_->bgzf) bgzf_close(h_->bgzf);
}

void SumstatsWriter::write(const std::string& text) {
  if (h_->bgzf) {
    if (bgzf_write(h_->bgzf, text.data(), text.size()) != static_cast<ssize_t>(text.size())) throw InputError(path_ + ": write failed");
  } else {
    h_->plain.write(text.data(), static_cast<std::streamsize>(text.size()));
    if (!h_->plain) throw InputError(path_ + ": write failed (disk full?)");
  }
}

void SumstatsWriter::close() {
  if (h_->bgzf) {
    const int status = bgzf_close(h_->bgzf);
    h_->bgzf = nullptr;
    if (status != 0) throw InputError(path_ + ": closing the BGZF stream failed");
  } else if (h_->plain.is_open()) {
    h_->plain.close();
    if (!h_->plain) throw InputError(path_ + ": closing failed (disk full?)");
  }
}

std::string read_sumstats_text(const std::filesystem::path& path) {
  BGZF* f = bgzf_open(path.string().c_str(), "r");  // reads plain files too
  if (!f) throw InputError(path.string() + ": cannot be opened");
  std::string out;
  char buffer[1 << 16];
  ssize_t got;
  while ((got = bgzf_read(f, buffer, sizeof buffer)) > 0) out.append(buffer, static_cast<size_t>(got));
  bgzf_close(f);
  if (got < 0) throw InputError(path.string() + ": corrupt compressed data");
  return out;
}

}  // namespace ledvae
