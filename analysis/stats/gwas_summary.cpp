#include "analysis/stats/gwas_summary.h"

#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <limits>

namespace ledvae {

namespace {
constexpr int kLinearBins = 1 << 17;
constexpr double kLogBin = 0.01, kLogTop = 10;
constexpr int kLogBins = 1000;  // kLogTop / kLogBin
}  // namespace

InflationAccumulator::InflationAccumulator() : linear_(kLinearBins, 0), log_(kLogBins, 0) {}

void InflationAccumulator::add(double minus_log10_p) {
  if (std::isnan(minus_log10_p)) return;
  const double p = std::pow(10.0, -minus_log10_p);
  ++count_;
  below_0_05_ += p < 0.05;
  linear_[static_cast<size_t>(std::clamp(static_cast<long>(p * kLinearBins), 0L, static_cast<long>(kLinearBins - 1)))]++;
  if (minus_log10_p >= kLogTop) tail_.push_back(minus_log10_p);
  else log_[static_cast<size_t>(std::clamp(static_cast<long>(minus_log10_p / kLogBin), 0L, static_cast<long>(kLogBins - 1)))]++;
}

double InflationAccumulator::share_below_0_05() const {
  return count_ ? static_cast<double>(below_0_05_) / static_cast<double>(count_) : std::nan("");
}

double InflationAccumulator::lambda_gc() const {
  if (count_ == 0) return std::nan("");
  const double half = 0.5 * static_cast<double>(count_);
  double cumulative = 0;
  double median_p = 0.5;
  for (int b = 0; b < kLinearBins; ++b) {
    const double in = static_cast<double>(linear_[static_cast<size_t>(b)]);
    if (cumulative + in >= half) {
      const double within = in > 0 ? (half - cumulative) / in : 0.5;
      median_p = (b + within) / kLinearBins;
      break;
    }
    cumulative += in;
  }
  const boost::math::chi_squared chi2(1);
  median_p = std::clamp(median_p, 1e-300, 1 - 1e-16);
  return boost::math::quantile(boost::math::complement(chi2, median_p)) / boost::math::quantile(chi2, 0.5);
}

std::vector<std::pair<double, double>> InflationAccumulator::qq_points() const {
  std::vector<std::pair<double, double>> out;
  const double n = static_cast<double>(count_);
  if (count_ == 0) return out;
  std::vector<double> tail = tail_;
  std::sort(tail.begin(), tail.end(), std::greater<double>());
  double rank = 0;  // points already placed, strongest first
  for (double observed : tail) {
    ++rank;
    out.emplace_back(-std::log10((rank - 0.5) / n), observed);
  }
  for (int b = kLogBins - 1; b >= 0; --b) {
    const double in = static_cast<double>(log_[static_cast<size_t>(b)]);
    if (in == 0) continue;
    out.emplace_back(-std::log10((rank + 0.5 * in) / n), (b + 0.5) * kLogBin);
    rank += in;
  }
  return out;
}

std::vector<Lead> clump_by_distance(std::vector<Association> hits, long long window_bp) {
  std::stable_sort(hits.begin(), hits.end(), [](const Association& a, const Association& b) {
    if (a.minus_log10_p != b.minus_log10_p) return a.minus_log10_p > b.minus_log10_p;
    if (a.chrom != b.chrom) return a.chrom < b.chrom;
    return a.pos < b.pos;
  });
  std::vector<char> taken(hits.size(), 0);
  std::vector<Lead> leads;
  for (size_t i = 0; i < hits.size(); ++i) {
    if (taken[i]) continue;
    Lead lead{hits[i], 1};
    taken[i] = 1;
    for (size_t j = i + 1; j < hits.size(); ++j)
      if (!taken[j] && hits[j].chrom == hits[i].chrom && std::llabs(hits[j].pos - hits[i].pos) <= window_bp) {
        taken[j] = 1;
        ++lead.clump_size;
      }
    leads.push_back(lead);
  }
  return leads;
}

}  // namespace ledvae
