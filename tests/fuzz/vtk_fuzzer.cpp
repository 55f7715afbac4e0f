// VTK legacy PolyData, through our size checks and VTK's reader.
#include "analysis/io/mesh_io.h"
#include "fuzz_input.h"

LEDVAE_FUZZ_TARGET(vtk) {
  const InputFile file(data, size, "fuzz.vtk");
  return only_refusals([&] { ledvae::read_vtk(file.path()); });
}
