// Dosage table: subject column, one column per variant, dosages in [0, 2] or missing.
#include "analysis/io/dosage_table.h"
#include "fuzz_input.h"

LEDVAE_FUZZ_TARGET(dosage) {
  const InputFile file(data, size, "fuzz_dosage.csv");
  return only_refusals([&] { ledvae::read_dosage_table(file.path()); });
}
