// `ledvae edit`: the interactive latent editor (viz/latent_editor.h) on a trained model.
#pragma once
#include <string>
#include <vector>

#include "encoder/trained_model.h"
#include "viz/latent_editor.h"

namespace ledvae {

// The editor's view of a trained model; the model must outlive the result (its decoder is captured).
EditableModel editable_model(const TrainedModel& model);

int edit_command(const std::vector<std::string>& args, const std::string& command_line);

}  // namespace ledvae
