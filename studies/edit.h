// `ledvae edit`: the interactive latent editor (viz/latent_editor.h) on a trained model, starting from
// the zero code or from one subject's code of a codes CSV.
#pragma once
#include <filesystem>
#include <optional>
#include <string>

#include "analysis/shape/model_directory.h"
#include "encoder/trained_model.h"
#include "viz/latent_editor.h"
#include "encoder/runtime.h"

namespace ledvae {

// The editor's direct manipulation: Adam on the owning region's codes (TrainedModel::fit_vertices), as
// `study manipulate` does it (the paper's 50 iterations at learning rate 0.1 by default).
struct DragSettings {
  int iterations = 50;
  double learning_rate = 0.1;
};

// The editor's view of a trained model; the model must outlive the result (its decoder is captured).
// Distances in the editor are in `unit`.
EditableModel editable_model(const TrainedModel& model, const DragSettings& drag = {}, const DistanceUnit& unit = {});

struct EditOptions {
  std::filesystem::path model_dir;
  std::filesystem::path codes;  // optional: start from a subject's code
  std::string subject;          // the subject of `codes` (default: its only row)
  EditorOptions editor;
  DragSettings drag;
  std::optional<double> mm_per_unit;  // default: the model's (model units when unknown)
  int threads = 0;
  Device device = Device::Cpu;
};

// Opens the window and returns when it is closed. UsageError without a display or for a bad option
// combination; InputError for a subject that is not in the codes.
void run_edit(const EditOptions& options);

}  // namespace ledvae
