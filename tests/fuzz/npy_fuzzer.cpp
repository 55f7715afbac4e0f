// NPY: header, dtype, shape against the file's size; as a matrix and as integers.
#include "analysis/io/npy.h"
#include "fuzz_input.h"

LEDVAE_FUZZ_TARGET(npy) {
  const InputFile file(data, size, "fuzz.npy");
  only_refusals([&] { ledvae::read_npy_matrix(file.path()); });
  return only_refusals([&] { ledvae::read_npy_integers(file.path()); });
}
