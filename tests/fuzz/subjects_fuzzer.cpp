// Subjects CSV: subject,file[,split] rows, paths relative to the file.
#include "analysis/shape/dataset.h"
#include "fuzz_input.h"

LEDVAE_FUZZ_TARGET(subjects) {
  const InputFile file(data, size, "fuzz_subjects.csv");
  return only_refusals([&] { ledvae::read_subjects_csv(file.path()); });
}
