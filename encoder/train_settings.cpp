#include "encoder/train_settings.h"

#include <nlohmann/json.hpp>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/shape/model_directory.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

struct SettingName {
  TrainSetting setting;
  const char* option;
};

constexpr SettingName kSettings[] = {
    {TrainSetting::Arch, "arch"},
    {TrainSetting::Epochs, "epochs"},
    {TrainSetting::BatchSize, "batch-size"},
    {TrainSetting::Lr, "lr"},
    {TrainSetting::LrDecay, "lr-decay"},
    {TrainSetting::WarmupEpochs, "warmup-epochs"},
    {TrainSetting::EarlyStopping, "early-stopping"},
    {TrainSetting::RegionMixing, "region-mixing"},
    {TrainSetting::Encoder, "encoder"},
    {TrainSetting::Generator, "generator"},
    {TrainSetting::Alpha, "alpha"},
    {TrainSetting::Beta, "beta"},
    {TrainSetting::Eta1, "eta1"},
    {TrainSetting::Eta2, "eta2"},
    {TrainSetting::Channels, "channels"},
    {TrainSetting::PaperLosses, "paper-losses"},
    {TrainSetting::Seed, "seed"},
    {TrainSetting::DipWeight, "dip-weight"},
    {TrainSetting::DipLambdaOd, "dip-lambda-od"},
    {TrainSetting::DipLambdaD, "dip-lambda-d"},
    {TrainSetting::DipCovariance, "dip-covariance"},
    {TrainSetting::ConsistencyWeight, "consistency-weight"},
    {TrainSetting::ConsistencyMargin, "consistency-margin"},
    {TrainSetting::CriticLr, "critic-lr"},
    {TrainSetting::CriticEvery, "critic-every"},
    {TrainSetting::Clip, "clip"},
    {TrainSetting::GradientPenalty, "gradient-penalty"},
    {TrainSetting::InstanceNoise, "instance-noise"},
};

void copy_setting(TrainSetting setting, const TrainOptions& from, TrainOptions& to) {
  switch (setting) {
    case TrainSetting::Arch: to.arch = from.arch; break;
    case TrainSetting::Epochs: to.epochs = from.epochs; break;  // the interrupted run's target
    case TrainSetting::BatchSize: to.batch_size = from.batch_size; break;
    case TrainSetting::Lr: to.lr = from.lr; break;
    case TrainSetting::LrDecay:
      to.lr_decay_every = from.lr_decay_every;
      to.lr_decay_factor = from.lr_decay_factor;
      break;
    case TrainSetting::WarmupEpochs: to.warmup_epochs = from.warmup_epochs; break;
    case TrainSetting::EarlyStopping: to.early_stopping_patience = from.early_stopping_patience; break;
    case TrainSetting::RegionMixing: to.region_mixing = from.region_mixing; break;
    case TrainSetting::Encoder: to.encoder = from.encoder; break;
    case TrainSetting::Generator: to.linear_generator = from.linear_generator; break;
    case TrainSetting::Alpha: to.alpha = from.alpha; break;
    case TrainSetting::Beta: to.beta = from.beta; break;
    case TrainSetting::Eta1: to.eta1 = from.eta1; break;
    case TrainSetting::Eta2: to.eta2 = from.eta2; break;
    case TrainSetting::Channels: to.channels = from.channels; break;
    case TrainSetting::PaperLosses: to.paper_losses = from.paper_losses; break;
    case TrainSetting::Seed: to.seed = from.seed; break;
    case TrainSetting::DipWeight: to.dip_weight = from.dip_weight; break;
    case TrainSetting::DipLambdaOd: to.dip_lambda_od = from.dip_lambda_od; break;
    case TrainSetting::DipLambdaD: to.dip_lambda_d = from.dip_lambda_d; break;
    case TrainSetting::DipCovariance: to.dip_reference_covariance = from.dip_reference_covariance; break;
    case TrainSetting::ConsistencyWeight: to.consistency_weight = from.consistency_weight; break;
    case TrainSetting::ConsistencyMargin: to.consistency_margin = from.consistency_margin; break;
    case TrainSetting::CriticLr: to.critic_lr = from.critic_lr; break;
    case TrainSetting::CriticEvery: to.critic_every = from.critic_every; break;
    case TrainSetting::Clip: to.clip = from.clip; break;
    case TrainSetting::GradientPenalty: to.gradient_penalty = from.gradient_penalty; break;
    case TrainSetting::InstanceNoise: to.instance_noise = from.instance_noise; break;
  }
}

TrainOptions checkpoint_options(const fs::path& state_file) {
  try {
    return train_options_from_hyperparameters(nlohmann::json::parse(read_file_bytes(state_file)).at("hyperparameters"));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(state_file.string() + ": not a checkpoint state (" + e.what() + ")");
  }
}

}  // namespace

const std::vector<TrainSetting>& all_train_settings() {
  static const std::vector<TrainSetting> settings = [] {
    std::vector<TrainSetting> all;
    for (const SettingName& s : kSettings) all.push_back(s.setting);
    return all;
  }();
  return settings;
}

const char* train_setting_option(TrainSetting setting) {
  for (const SettingName& s : kSettings)
    if (s.setting == setting) return s.option;
  return "?";
}

TrainOptions resolve_train_options(TrainOptions t, const TrainSettings& given, const fs::path& model_dir) {
  const auto unset = [&](TrainSetting s) { return given.count(s) == 0; };
  if (is_gan_arch(t.arch)) {
    if (unset(TrainSetting::Lr)) t.lr = 1e-4;
    if (unset(TrainSetting::LrDecay)) t.lr_decay_every = 0;
    if (unset(TrainSetting::WarmupEpochs)) t.warmup_epochs = 0;
    if (unset(TrainSetting::EarlyStopping)) t.early_stopping_patience = 0;
  }
  if (t.arch == Arch::SdVae && t.preset == TrainPreset::Reference && unset(TrainSetting::BatchSize)) t.batch_size = 4;
  if (!t.resume) return t;
  const fs::path state_file = ModelDirectory::checkpoint_state(ModelDirectory(model_dir).checkpoint_folder());
  if (!fs::exists(state_file)) return t;  // the trainer reports the missing checkpoint
  const TrainOptions saved = checkpoint_options(state_file);
  for (TrainSetting s : all_train_settings())
    if (unset(s)) copy_setting(s, saved, t);
  return t;
}

}  // namespace ledvae
