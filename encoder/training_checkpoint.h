// A training run's checkpoint (checkpoint/: weights, optimisers, the best epoch's weights, state.json
// with the hyper-parameters and the log) and weight snapshots of a module, in module order.
#pragma once
#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "encoder/network.h"
#include "encoder/training_step.h"
#include "encoder/trainer.h"

namespace ledvae {

nlohmann::json log_json(const std::vector<EpochLog>& rows);
std::vector<EpochLog> log_from_json(const nlohmann::json& j);  // older checkpoints' shorter rows read as 0

// Copies of every parameter and buffer, in module order.
using WeightSnapshot = std::vector<torch::Tensor>;
WeightSnapshot snapshot_weights(torch::nn::Module& module);
void restore_weights(torch::nn::Module& module, const WeightSnapshot& weights);
// Saves `weights` through the module (whose own weights are put back afterwards).
void save_weights(torch::nn::Module& module, const WeightSnapshot& weights, const std::filesystem::path& file);

// Writes checkpoint/ of `model_dir` as one staged folder; best: the best validation epoch's weights when
// early stopping keeps them (else empty).
void save_checkpoint(const std::filesystem::path& model_dir, LedVaeNetwork& net, const torch::optim::Optimizer& optimiser,
                     const torch::optim::Optimizer* critic_optimiser, const nlohmann::json& hyper, int epoch,
                     const std::vector<EpochLog>& log, const WeightSnapshot& best);

// The message of a diverged iteration: its losses, what the checkpoint holds (last_checkpoint: its epoch, 0
// when none was written) and the advice to train again with a smaller learning rate than `lr`.
std::string divergence_message(const std::filesystem::path& model_dir, int epoch, int iteration, int iterations, const StepLosses& l,
                               int last_checkpoint, double lr);

}  // namespace ledvae
