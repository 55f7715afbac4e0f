// model.json: the format check, the layout it declares (regions, levels, template, signed distance)
// and the unit.
#include <optional>

#include "analysis/shape/model_directory.h"
#include "fuzz_input.h"

LEDVAE_FUZZ_TARGET(manifest) {
  const InputFile file(data, size, "model.json");
  const ledvae::ModelDirectory dir(file.path().parent_path());
  return only_refusals([&] {
    const nlohmann::json manifest = dir.read_manifest();
    ledvae::read_manifest_layout(manifest, dir.manifest_file());
    try {
      ledvae::resolve_mm_per_unit(std::nullopt, manifest, "fuzz");
    } catch (const ledvae::UsageError&) {
      // a model without a unit: the command line must give it
    }
  });
}
