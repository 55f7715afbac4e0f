// The training policy for settings a caller left unset (encoder/train_settings.h), and the command line's
// `train` options resolving to exactly what the library gives for the same settings.
#include "encoder/train_settings.h"

#include <gtest/gtest.h>

#include "analysis/core/errors.h"
#include "analysis/shape/model_directory.h"
#include "cli/command_options.h"
#include "test_support.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::ScratchDir;

TrainOptions with_arch(TrainPreset preset, Arch arch) {
  TrainOptions t = preset_train_options(preset);
  t.arch = arch;
  return t;
}

TEST(TrainSettings, AGanTrainsAtTheReferenceFixedRateUnlessTold) {
  const TrainOptions gan = resolve_train_options(with_arch(TrainPreset::Default, Arch::Lsgan), {TrainSetting::Arch}, "");
  EXPECT_EQ(gan.lr, 1e-4);
  EXPECT_EQ(gan.lr_decay_every, 0);
  EXPECT_EQ(gan.warmup_epochs, 0);
  EXPECT_EQ(gan.early_stopping_patience, 0);
  TrainOptions told = with_arch(TrainPreset::Default, Arch::LedWgan);
  told.lr = 3e-4;
  told.warmup_epochs = 2;
  const TrainOptions kept = resolve_train_options(told, {TrainSetting::Arch, TrainSetting::Lr, TrainSetting::WarmupEpochs}, "");
  EXPECT_EQ(kept.lr, 3e-4);
  EXPECT_EQ(kept.warmup_epochs, 2);
  EXPECT_EQ(kept.early_stopping_patience, 0);
  // Not a GAN: the preset's schedule stands.
  const TrainOptions vae = resolve_train_options(with_arch(TrainPreset::Default, Arch::Vae), {TrainSetting::Arch}, "");
  EXPECT_EQ(vae.lr, preset_train_options(TrainPreset::Default).lr);
  EXPECT_EQ(vae.lr_decay_every, preset_train_options(TrainPreset::Default).lr_decay_every);
}

TEST(TrainSettings, TheReferenceSdVaeDrawsFourMeshesABatch) {
  EXPECT_EQ(resolve_train_options(with_arch(TrainPreset::Reference, Arch::SdVae), {TrainSetting::Arch}, "").batch_size, 4);
  EXPECT_EQ(resolve_train_options(with_arch(TrainPreset::Reference, Arch::LedVae), {TrainSetting::Arch}, "").batch_size, 16);
  EXPECT_EQ(resolve_train_options(with_arch(TrainPreset::Default, Arch::SdVae), {TrainSetting::Arch}, "").batch_size,
            preset_train_options(TrainPreset::Default).batch_size);
  TrainOptions told = with_arch(TrainPreset::Reference, Arch::SdVae);
  told.batch_size = 8;
  EXPECT_EQ(resolve_train_options(told, {TrainSetting::Arch, TrainSetting::BatchSize}, "").batch_size, 8);
}

TEST(TrainSettings, AResumedRunTakesEveryUnsetSettingFromTheCheckpoint) {
  ScratchDir dir;
  const fs::path checkpoint = ModelDirectory(dir.path()).checkpoint_folder();
  fs::create_directories(checkpoint);
  testing::write_text(ModelDirectory::checkpoint_state(checkpoint),
                      R"({"hyperparameters": {"arch": "vae", "epochs": 12, "batch_size": 8, "lr": 0.002, "seed": 7,
                          "lr_decay_every": 3, "lr_decay_factor": 0.25, "encoder": "local"}})");
  TrainOptions t = preset_train_options(TrainPreset::Default);
  t.resume = true;
  t.seed = 7;
  t.epochs = 20;
  const TrainOptions r = resolve_train_options(t, {TrainSetting::Seed, TrainSetting::Epochs}, dir.path());
  EXPECT_EQ(r.arch, Arch::Vae);
  EXPECT_EQ(r.batch_size, 8);
  EXPECT_EQ(r.lr, 0.002);
  EXPECT_EQ(r.lr_decay_every, 3);
  EXPECT_EQ(r.lr_decay_factor, 0.25);
  EXPECT_EQ(r.encoder, EncoderKind::Local);
  EXPECT_EQ(r.epochs, 20);  // given: the run may grow
  // Without resume nothing is read.
  t.resume = false;
  EXPECT_EQ(resolve_train_options(t, {}, dir.path()).arch, preset_train_options(TrainPreset::Default).arch);
  testing::write_text(ModelDirectory::checkpoint_state(checkpoint), R"({"weights": 1})");
  t.resume = true;
  EXPECT_NE(testing::input_error_of([&] { resolve_train_options(t, {}, dir.path()); }).find("not a checkpoint state"),
            std::string::npos);
}

TEST(TrainSettings, EverySettingHasItsOwnOption) {
  const po::options_description table = train_option_table();
  std::set<std::string> options;
  for (TrainSetting s : all_train_settings()) {
    options.insert(train_setting_option(s));
    EXPECT_NE(table.find_nothrow(train_setting_option(s), false), nullptr) << train_setting_option(s);
  }
  EXPECT_EQ(options.size(), all_train_settings().size());
}

// The command's options resolve through the same policy as a library call with the same settings.
TEST(TrainSettings, TheCommandLineGivesWhatTheLibraryGives) {
  ScratchDir dir;
  const auto parse = [&](std::vector<std::string> args) {
    args.insert(args.begin(), {"--model", dir.path().string()});
    po::variables_map vm;
    po::store(po::command_line_parser(args).options(train_option_table()).run(), vm);
    po::notify(vm);
    return train_options(vm, "ledvae train");
  };
  struct Case {
    std::vector<std::string> args;
    TrainOptions library;
  };
  TrainOptions gan = with_arch(TrainPreset::Default, Arch::Lsgan);
  gan.seed = 4;
  gan = resolve_train_options(gan, {TrainSetting::Arch, TrainSetting::Seed}, dir.path());
  TrainOptions gan_lr = with_arch(TrainPreset::Default, Arch::Wgan);
  gan_lr.lr = 5e-4;
  gan_lr = resolve_train_options(gan_lr, {TrainSetting::Arch, TrainSetting::Lr}, dir.path());
  const TrainOptions sd = resolve_train_options(with_arch(TrainPreset::Reference, Arch::SdVae), {TrainSetting::Arch}, dir.path());
  const TrainOptions plain = resolve_train_options(preset_train_options(TrainPreset::Default), {}, dir.path());
  for (const Case& c : {Case{{"--arch", "lsgan", "--seed", "4"}, gan}, Case{{"--arch", "wgan", "--lr", "5e-4"}, gan_lr},
                        Case{{"--preset", "reference", "--arch", "sd-vae"}, sd}, Case{{}, plain}}) {
    const TrainOptions cli = parse(c.args);
    const std::string what = c.args.empty() ? "(defaults)" : c.args[1];
    EXPECT_EQ(cli.arch, c.library.arch) << what;
    EXPECT_EQ(cli.lr, c.library.lr) << what;
    EXPECT_EQ(cli.lr_decay_every, c.library.lr_decay_every) << what;
    EXPECT_EQ(cli.warmup_epochs, c.library.warmup_epochs) << what;
    EXPECT_EQ(cli.early_stopping_patience, c.library.early_stopping_patience) << what;
    EXPECT_EQ(cli.batch_size, c.library.batch_size) << what;
    EXPECT_EQ(cli.seed, c.library.seed) << what;
    EXPECT_EQ(cli.epochs, c.library.epochs) << what;
    EXPECT_EQ(cli.alpha, c.library.alpha) << what;
    EXPECT_EQ(cli.linear_generator, c.library.linear_generator) << what;
  }
}

}  // namespace
}  // namespace ledvae
