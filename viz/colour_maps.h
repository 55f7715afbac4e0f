// Colour maps for per-vertex scalar fields, t in [0, 1] (clamped) -> 8-bit RGB. Sequential: a
// plasma-like ramp (dark violet -> magenta -> orange -> yellow) for distances from 0 to a maximum;
// diverging: blue -> white -> red for signed displacements, white at t = 0.5 (value 0 of +-max).
#pragma once
#include <array>
#include <string>

namespace ledvae {

enum class ColourMap { Sequential, Diverging };
ColourMap parse_colour_map(const std::string& name);  // sequential | diverging, else UsageError

using Rgb = std::array<unsigned char, 3>;
Rgb map_colour(ColourMap map, double t);

}  // namespace ledvae
