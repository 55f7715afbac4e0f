// CSV: quoting, line endings, ragged rows.
#include "analysis/io/csv.h"
#include "fuzz_input.h"

LEDVAE_FUZZ_TARGET(csv) {
  const InputFile file(data, size, "fuzz.csv");
  return only_refusals([&] { ledvae::read_csv(file.path()); });
}
