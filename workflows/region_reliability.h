// How far a registration can be trusted, region by region: computed from a fit (register writes it to
// regions.csv) and read back by the studies, which never call an unreliable region deviating.
#pragma once
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "analysis/geometry/registration.h"

namespace ledvae {

// How far a registration can be trusted in one region: the share of its vertices that a scan point
// supports and their median distance to the scan (mm, or model units); reliable when the share is at least
// flag_support and the median at most flag_distance_mm (register's --flag-support and --flag-distance-mm),
// and the whole fit's median distance (fit.distance_median) at most flag_distance_mm too: a fit register
// calls poor vouches for no region.
// register writes one row per scan and region to regions.csv.
struct RegionReliability {
  std::string region;
  int vertices = 0;
  double support_share = 0, distance_median = 0;
  bool reliable = false;
};
std::vector<RegionReliability> region_reliability(const Registration& fit,
                                                  const std::vector<std::pair<std::string, std::vector<int>>>& regions,
                                                  double mm_per_unit, double flag_distance_mm, double flag_support);

// register's regions.csv read back: per subject, per region, whether its registration is reliable.
// InputError naming the file and line for a missing column or a reliable value other than 0 or 1.
using RegionReliabilityTable = std::map<std::string, std::map<std::string, bool>>;  // subject -> region -> reliable
RegionReliabilityTable read_region_reliability(const std::filesystem::path& file);

}  // namespace ledvae
