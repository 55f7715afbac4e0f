// The hyper-parameters of TrainOptions a caller can set, and the library's policy for those it left
// unset: a GAN's fixed rates, the reference SD-VAE's batch of 4, and on resume the checkpoint's values.
#pragma once
#include <filesystem>
#include <set>
#include <vector>

#include "encoder/trainer.h"

namespace ledvae {

enum class TrainSetting {
  Arch, Epochs, BatchSize, Lr, LrDecay, WarmupEpochs, EarlyStopping, RegionMixing, Encoder, Generator, Alpha, Beta,
  Eta1, Eta2, Channels, PaperLosses, Seed, DipWeight, DipLambdaOd, DipLambdaD, DipCovariance, ConsistencyWeight,
  ConsistencyMargin, CriticLr, CriticEvery, Clip, GradientPenalty, InstanceNoise
};
using TrainSettings = std::set<TrainSetting>;

const std::vector<TrainSetting>& all_train_settings();
const char* train_setting_option(TrainSetting setting);  // its command-line option, e.g. "batch-size"

// `options` with every setting not in `given` decided by the policy:
// - a GAN trains at the reference's fixed rate 1e-4, without decay, warm-up or early stopping (the default
//   preset's schedule and early stopping are the VAEs'; a GAN's validation loss is its critic's);
// - the reference preset's SD-VAE draws 4 meshes a batch (16 once swapped), not the other models' 16;
// - with options.resume, the checkpoint's value in `model_dir` (the trainer still refuses a given value
//   that differs from it, naming it). InputError naming state.json when it is not a checkpoint's.
TrainOptions resolve_train_options(TrainOptions options, const TrainSettings& given, const std::filesystem::path& model_dir);

}  // namespace ledvae
