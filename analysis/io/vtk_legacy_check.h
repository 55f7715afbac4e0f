// The geometry sections of a legacy VTK file (POINTS, VERTICES, LINES, POLYGONS, TRIANGLE_STRIPS, in the
// classic and the 5.1 OFFSETS/CONNECTIVITY layouts, ASCII or BINARY big-endian) walked and checked before
// VTK reads the file: VTK 9.1's reader dereferences null when such a section ends early (a fuzzing finding).
#pragma once
#include <string>

namespace ledvae {

// InputError naming the file and the section that is truncated, malformed or indexes a missing point.
// Sections after the cells (POINT_DATA, CELL_DATA, FIELD, METADATA) are left to VTK.
void check_vtk_legacy_geometry(const std::string& bytes, const std::string& file);

}  // namespace ledvae
