// PLINK 1 binary genotypes: the input is three files separated by the line "==": the .fam, the .bim and
// the .bed, read to the end in blocks of 3 variants.
#include <string>

#include "analysis/io/plink_bed.h"
#include "fuzz_input.h"

LEDVAE_FUZZ_TARGET(plink) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const size_t first = text.find("\n==\n"), second = first == std::string::npos ? first : text.find("\n==\n", first + 4);
  if (second == std::string::npos) return 0;
  const std::string fam = text.substr(0, first + 1), bim = text.substr(first + 4, second + 1 - (first + 4)), bed = text.substr(second + 4);
  const InputFile f(reinterpret_cast<const std::uint8_t*>(fam.data()), fam.size(), "fuzz.fam");
  const InputFile b(reinterpret_cast<const std::uint8_t*>(bim.data()), bim.size(), "fuzz.bim");
  const InputFile g(reinterpret_cast<const std::uint8_t*>(bed.data()), bed.size(), "fuzz.bed");
  return only_refusals([&] {
    ledvae::PlinkBedSource source(f.path().parent_path() / "fuzz");
    ledvae::GenotypeBlock block;
    while (source.next_block(3, block)) {
    }
  });
}
