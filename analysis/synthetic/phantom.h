// The built-in head phantom: a procedural, closed head (cranium, forehead, eye sockets, nose, cheeks,
// mouth, chin, jaw, ears, temples, back, neck) with 12 named, coloured regions; y up, z towards the
// face, x to the head's left; units are decimetres (the head is about 2.2 units tall).
#pragma once
#include <string>
#include <vector>

#include "analysis/geometry/mesh.h"
#include "analysis/shape/regions.h"

namespace ledvae {

struct Phantom {
  Mesh mesh;                          // coloured by region (RGBA), counter-clockwise outward faces
  std::vector<PaletteEntry> palette;  // names and colours of the regions the mesh really has
  std::vector<std::string> too_small; // regions with fewer than 3 feature vertices at this resolution
};

// A cube-sphere with 6 n^2 + 2 vertices, n chosen so the count is as close as possible to
// target_vertices (at least 386). Deterministic.
Phantom make_phantom(int target_vertices = 5000);

}  // namespace ledvae
