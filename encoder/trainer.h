// `ledvae train`: trains the LED-VAE (or the plain VAE, eta1 = eta2 = 0) of a prepared model
// directory. Torch-free interface; writes network.pt, train_log.csv and a "training" block in
// model.json; checkpoints (weights, Adam state, epoch) in checkpoint/ every N epochs and at the end.
#pragma once
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "encoder/runtime.h"

namespace ledvae {

// The trainable architectures: the LED-VAE, and the plain VAE (the same network, eta1 = eta2 = 0).
enum class Arch { LedVae, Vae };
Arch parse_arch(const std::string& name);  // "led-vae" or "vae"; UsageError naming --arch otherwise
const char* arch_name(Arch arch);

struct TrainOptions {
  Arch arch = Arch::LedVae;
  int epochs = 40;
  int batch_size = 16;
  double lr = 1e-4;
  // Step decay (not in the reference): lr * factor^floor((epoch - 1) / every); every = 0 keeps lr fixed.
  int lr_decay_every = 0;
  double lr_decay_factor = 0.5;
  std::optional<double> alpha, beta, eta1, eta2;  // UHM defaults: led-vae 50, 1e-4, 1, 0.5; vae 1, 1e-4
  std::vector<int> channels;             // default 32 per level, 64 at the coarsest
  std::uint64_t seed = 1;
  int threads = 0;
  Device device = Device::Cpu;
  int checkpoint_every = 5;
  bool resume = false;
  bool paper_losses = false;             // the paper's loss forms instead of the reference code's
  std::string command_line;
};

struct EpochLog {
  int epoch = 0;
  double train_total = 0, train_reconstruction = 0, train_kl = 0, train_laplacian = 0, train_le_encoder = 0,
         train_le_generator = 0, val_total = 0, val_reconstruction = 0, seconds = 0, lr = 0;
};

struct TrainReport {
  std::vector<EpochLog> epochs;
  int first_epoch = 1;  // > 1 when resumed
  double seconds = 0;
  int train_meshes = 0, val_meshes = 0, iterations_per_epoch = 0;
};

TrainReport train_model(const std::filesystem::path& model_dir, const TrainOptions& options);

// The options recorded as a checkpoint's or model.json's hyper-parameters (the inverse of what
// training records; keys absent keep the defaults). nlohmann::json::exception on a mistyped value.
TrainOptions train_options_from_hyperparameters(const nlohmann::json& hyperparameters);

}  // namespace ledvae
