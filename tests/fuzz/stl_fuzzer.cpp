// STL: binary (triangle count against the file's size) and ASCII (solid/facet/vertex), welded by position.
#include "analysis/io/mesh_io.h"
#include "fuzz_input.h"

LEDVAE_FUZZ_TARGET(stl) {
  const InputFile file(data, size, "fuzz.stl");
  return only_refusals([&] { ledvae::read_stl(file.path()); });
}
