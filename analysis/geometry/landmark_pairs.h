// Landmarks named on both a scan and the template, in the template's order: the scan's points (rows,
// the scan's frame) and the template vertices they mark.
#pragma once
#include <string>
#include <vector>

#include "analysis/geometry/mesh.h"

namespace ledvae {

struct LandmarkPairs {
  Vertices scan_points;
  std::vector<int> template_vertices;
  std::vector<std::string> names;
};

}  // namespace ledvae
