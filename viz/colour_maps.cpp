#include "viz/colour_maps.h"

#include <algorithm>
#include <cmath>

#include "analysis/core/enum_names.h"
#include "analysis/core/errors.h"

namespace ledvae {

namespace {
struct Stop {
  double t, r, g, b;
};
// Plasma-like stops (sampled by eye from matplotlib's plasma) and a blue-white-red diverging ramp.
const Stop kSequential[] = {{0.0, 13, 8, 135}, {0.25, 126, 3, 168}, {0.5, 204, 71, 120}, {0.75, 248, 149, 64}, {1.0, 240, 249, 33}};
const Stop kDiverging[] = {{0.0, 33, 102, 172}, {0.25, 146, 197, 222}, {0.5, 247, 247, 247}, {0.75, 244, 165, 130}, {1.0, 178, 24, 43}};

template <size_t N>
Rgb interpolate(const Stop (&stops)[N], double t) {
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0);
  size_t k = 0;
  while (k + 2 < N && t > stops[k + 1].t) ++k;
  const Stop &a = stops[k], &b = stops[k + 1];
  const double u = (t - a.t) / (b.t - a.t);
  auto mix = [&](double x, double y) { return static_cast<unsigned char>(std::lround(x + (y - x) * u)); };
  return {mix(a.r, b.r), mix(a.g, b.g), mix(a.b, b.b)};
}
}  // namespace

ColourMap parse_colour_map(const std::string& name) {
  static constexpr EnumName<ColourMap> names[] = {{ColourMap::Sequential, "sequential"}, {ColourMap::Diverging, "diverging"}};
  return parse_enum(names, name, "--colour-map");
}

Rgb map_colour(ColourMap map, double t) {
  return map == ColourMap::Sequential ? interpolate(kSequential, t) : interpolate(kDiverging, t);
}

}  // namespace ledvae
