// OBJ: v and f lines in every index form, negative indices, everything else ignored.
#include "analysis/io/mesh_io.h"
#include "fuzz_input.h"

LEDVAE_FUZZ_TARGET(obj) {
  const InputFile file(data, size, "fuzz.obj");
  return only_refusals([&] { ledvae::read_obj(file.path()); });
}
