// PLY: ascii and both binary forms, any scalar types, colours; declared counts against the file's size.
#include <string>

#include "analysis/io/mesh_io.h"
#include "fuzz_input.h"

LEDVAE_FUZZ_TARGET(ply) {
  return only_refusals([&] { ledvae::parse_ply(std::string(reinterpret_cast<const char*>(data), size), "fuzz.ply"); });
}
