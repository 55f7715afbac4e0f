// VCF through htslib: header, samples, GT and DS, read to the end in blocks of 4 records.
#include "analysis/io/vcf_source.h"
#include "fuzz_input.h"

LEDVAE_FUZZ_TARGET(vcf) {
  const InputFile file(data, size, "fuzz.vcf");
  return only_refusals([&] {
    ledvae::VcfSource source(file.path());
    ledvae::GenotypeBlock block;
    while (source.next_block(4, block)) {
    }
  });
}
