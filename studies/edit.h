// `ledvae edit`: the interactive latent editor (viz/latent_editor.h) on a trained model, starting from
// the zero code or from one subject's code of a codes CSV.
#pragma once
#include <filesystem>
#include <string>

#include "encoder/trained_model.h"
#include "viz/latent_editor.h"
#include "encoder/runtime.h"

namespace ledvae {

// The editor's view of a trained model; the model must outlive the result (its decoder is captured).
EditableModel editable_model(const TrainedModel& model);

struct EditOptions {
  std::filesystem::path model_dir;
  std::filesystem::path codes;  // optional: start from a subject's code
  std::string subject;          // the subject of `codes` (default: its only row)
  EditorOptions editor;
  int threads = 0;
  Device device = Device::Cpu;
};

// Opens the window and returns when it is closed. UsageError without a display or for a bad option
// combination; InputError for a subject that is not in the codes.
void run_edit(const EditOptions& options);

}  // namespace ledvae
