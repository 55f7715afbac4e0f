// Landmark CSVs: the same bytes as template landmarks (name,vertex of a 5,023-vertex template) and as
// scan landmarks (name,x,y,z or subject,name,x,y,z).
#include "analysis/io/landmarks.h"
#include "fuzz_input.h"

LEDVAE_FUZZ_TARGET(landmarks) {
  const InputFile file(data, size, "fuzz.csv");
  only_refusals([&] { ledvae::read_template_landmarks(file.path(), 5023); });
  return only_refusals([&] { ledvae::read_scan_landmarks(file.path()); });
}
