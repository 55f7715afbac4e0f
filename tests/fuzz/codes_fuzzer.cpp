// Codes CSV for a layout of two regions with two latents each: columns, numbers, sigma, code_kind.
#include "analysis/io/codes.h"
#include "fuzz_input.h"

LEDVAE_FUZZ_TARGET(codes) {
  const InputFile file(data, size, "fuzz_codes.csv");
  return only_refusals([&] { ledvae::read_codes_csv(file.path(), {"nose", "chin"}, 2); });
}
