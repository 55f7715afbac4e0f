// The network shape and loss weights of a model: from the train options (with the per-architecture
// defaults of the reference UHM configs) when training, from model.json's "training" block when loading.
#pragma once
#include <nlohmann/json.hpp>

#include "analysis/shape/model_directory.h"
#include "encoder/network.h"
#include "encoder/trainer.h"
#include "encoder/training_step.h"

namespace ledvae {

struct ModelConfig {
  CodeSource code_source = CodeSource::Encoder;  // led-ae: the eigenprojections
  NetworkShape shape;
  LossWeights weights;
  GanWeights gan;          // GANs only
  double critic_lr = 0;    // GANs only
  double gan_clip = 0;     // WGANs: weight clipping (0: none)
  bool paper_losses = false;
  nlohmann::json hyperparameters;  // everything above plus arch, batch size, lr, seed
};

ModelConfig resolve_model_config(const PreparedModel& model, const TrainOptions& options);
// InputError naming model.json when it has no training block (the model was prepared, not trained).
ModelConfig model_config_from_manifest(const PreparedModel& model, const std::filesystem::path& model_dir);

}  // namespace ledvae
