#include "workflows/region_reliability.h"

#include "analysis/core/errors.h"
#include "analysis/io/csv.h"

namespace ledvae {

std::vector<RegionReliability> region_reliability(const Registration& fit,
                                                  const std::vector<std::pair<std::string, std::vector<int>>>& regions,
                                                  double mm_per_unit, double flag_distance_mm, double flag_support) {
  std::vector<RegionReliability> out;
  // A fit that register calls poor (its median surface distance above the flag) vouches for no region:
  // it failed as a whole, typically by sliding, and a region of it can still lie on the scan.
  const bool poor_fit = fit.distance_median * mm_per_unit > flag_distance_mm;
  for (const auto& [name, vertices] : regions) {
    RegionReliability g;
    g.region = name;
    g.vertices = static_cast<int>(vertices.size());
    std::vector<bool> supported(fit.supported.size(), false);
    int count = 0;
    for (const int v : vertices)
      if (fit.supported[static_cast<size_t>(v)]) supported[static_cast<size_t>(v)] = true, ++count;
    g.support_share = vertices.empty() ? 0.0 : static_cast<double>(count) / static_cast<double>(vertices.size());
    g.distance_median = count ? masked_quantile(fit.distance, supported, 0.5) * mm_per_unit : 0.0;
    g.reliable = !poor_fit && count > 0 && g.support_share >= flag_support && g.distance_median <= flag_distance_mm;
    out.push_back(g);
  }
  return out;
}

RegionReliabilityTable read_region_reliability(const std::filesystem::path& file) {
  const CsvTable t = read_csv(file);
  const int subject = t.column("subject"), region = t.column("region"), reliable = t.column("reliable");
  RegionReliabilityTable table;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const double value = t.number(r, reliable);
    if (value != 0 && value != 1)
      throw InputError(file.string() + ": line " + std::to_string(t.line_numbers[r]) + ": reliable is " +
                       t.rows[r][static_cast<size_t>(reliable)] + ", expected 0 or 1");
    table[t.rows[r][static_cast<size_t>(subject)]][t.rows[r][static_cast<size_t>(region)]] = value == 1;
  }
  if (table.empty()) throw InputError(file.string() + ": no rows (expected register's regions.csv)");
  return table;
}

}  // namespace ledvae
