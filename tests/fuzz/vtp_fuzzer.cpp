// VTK XML PolyData, through our size checks and VTK's reader.
#include "analysis/io/mesh_io.h"
#include "fuzz_input.h"

LEDVAE_FUZZ_TARGET(vtp) {
  const InputFile file(data, size, "fuzz.vtp");
  return only_refusals([&] { ledvae::read_vtk(file.path()); });
}
