// Summaries of streamed GWAS p-values in bounded memory: the genomic inflation factor lambda_GC (the
// median of the chi^2(1) statistics that the p-values correspond to, over its null value 0.4549), the
// share of p below 0.05, and the points of a QQ plot; and clumping of associated variants by distance.
#pragma once
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace ledvae {

class InflationAccumulator {
 public:
  InflationAccumulator();
  void add(double minus_log10_p);
  long long count() const { return count_; }
  double share_below_0_05() const;  // exact
  // Within 2e-5 of the median of the chi^2(1) quantiles (p resolved to 2^-17 near the median); NaN when empty.
  double lambda_gc() const;
  // (expected, observed) -log10 p pairs, largest first: one per occupied bin of 0.01 in -log10 p, and
  // every p below 1e-10 exactly.
  std::vector<std::pair<double, double>> qq_points() const;

 private:
  std::vector<std::uint64_t> linear_;  // p in 2^17 equal bins of [0, 1]
  std::vector<std::uint64_t> log_;     // -log10 p in bins of 0.01 up to 10
  std::vector<double> tail_;           // -log10 p above 10
  long long count_ = 0, below_0_05_ = 0;
};

// One associated variant of one test.
struct Association {
  std::string chrom, id;
  long long pos = 0;
  double minus_log10_p = 0, canonical_correlation = 0;
};

struct Lead {
  Association variant;   // the strongest of its clump
  int clump_size = 1;    // it and the weaker variants within the window on its chromosome
};

// Greedy clumping as plink --clump by distance: the strongest association leads, every other within
// window_bp on the same chromosome joins its clump; then the strongest left, and so on. Ties in p go
// to the earlier position. Leads strongest first.
std::vector<Lead> clump_by_distance(std::vector<Association> hits, long long window_bp);

}  // namespace ledvae
