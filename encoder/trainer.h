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

#include "encoder/encoder_kind.h"
#include "encoder/runtime.h"
#include "encoder/train_world.h"

namespace ledvae {

// The trainable architectures: the LED-VAE, the plain VAE (the same network, eta1 = eta2 = 0), and
// led-ae, beyond the paper: an autoencoder whose encoder is the local eigenprojection itself (mu = zhat(X)
// exactly, deterministic, no KL), so that only the generator is learned and the codes are local by
// construction.
// pca and pca-bundle: the classical linear baselines (analysis/shape/shape_pca.h), fitted in one pass:
// one PCA of the training shapes with latent-size components, or one PCA per region with kappa each.
// dip-vae-i and sd-vae: the paper's disentangling VAE baselines on the same network (Kumar et al. 2018;
// Foti et al. 2022's swap-disentangled VAE), without local eigenprojection terms.
// lsgan, wgan, led-lsgan, led-wgan: the spiral generator against a spiral discriminator or critic
// (training_step.h), with the LE term on the generator for the LED variants; they have no encoder.
enum class Arch { LedVae, Vae, LedAe, Pca, PcaBundle, DipVaeI, SdVae, Lsgan, Wgan, LedLsgan, LedWgan };
// "led-vae", "vae", "led-ae", "pca", "pca-bundle", "dip-vae-i", "sd-vae", "lsgan", "wgan", "led-lsgan",
// "led-wgan"; UsageError naming --arch otherwise.
Arch parse_arch(const std::string& name);
inline bool is_gan_arch(Arch arch) { return arch == Arch::Lsgan || arch == Arch::Wgan || arch == Arch::LedLsgan || arch == Arch::LedWgan; }
inline bool is_wgan_arch(Arch arch) { return arch == Arch::Wgan || arch == Arch::LedWgan; }
const char* arch_name(Arch arch);
inline bool is_linear_arch(Arch arch) { return arch == Arch::Pca || arch == Arch::PcaBundle; }

// Two sets of defaults. Default: what converges on a CPU budget (measured in the README: Adam 1e-3
// with a one-epoch warm-up and halving every 10 epochs, batch 4, alpha 0, eta1 0.5, eta2 0.05, early
// stopping after 5 epochs without a better validation loss). Reference: the authors' UHM configs
// (Adam 1e-4 fixed, batch 16, alpha 50 (vae 1), eta1 1, eta2 0.5, every epoch run).
enum class TrainPreset { Default, Reference };
TrainPreset parse_train_preset(const std::string& name);  // "default" or "reference"; UsageError otherwise

struct TrainOptions {
  TrainPreset preset = TrainPreset::Default;  // picks the defaults of alpha, eta1 and eta2 below
  // led-ae by default: its code is zhat itself, local by construction, and with the fitted linear path
  // it learns in an epoch (README: "Which model train makes"); the reference preset trains the LED-VAE.
  Arch arch = Arch::LedAe;
  int epochs = 40;
  int batch_size = 4;
  double lr = 1e-3;
  // Step decay: lr * factor^floor((epoch - 1) / every); every = 0 keeps lr fixed.
  int lr_decay_every = 10;
  double lr_decay_factor = 0.5;
  int warmup_epochs = 1;             // linear ramp of lr over the first iterations (0: none)
  int early_stopping_patience = 5;   // stop after this many epochs without a better val loss (0: never)
  std::optional<double> max_minutes; // wall-clock budget: no epoch is started that would pass it
  // Share of training batches whose regions are mixed across the batch: region w of mesh b is taken from
  // mesh pi_w(b) (pi_w a seeded permutation per region), blended over the border fade (graph.h). Real
  // faces are correlated across regions and an encoder that sees only them learns to borrow from the
  // neighbours; mixed meshes break the correlation, and their LE targets are exact. 0: none.
  double region_mixing = 0.0;
  std::optional<double> alpha, beta, eta1, eta2;  // default preset: 0, 1e-4, 0.5, 0.05; reference: 50 (vae 1), 1e-4, 1, 0.5
  // dip-vae-i: weight, lambda_od, lambda_d (the reference's 1, 10, 100) and the covariance's form:
  // centred over the batch (the standard definition) or the reference code's (losses.h).
  double dip_weight = 1, dip_lambda_od = 10, dip_lambda_d = 100;
  bool dip_reference_covariance = false;
  // sd-vae: weight of the latent consistency and its two margins (the reference's 1, 0.5, 0.5). Each batch
  // of batch_size meshes becomes batch_size^2 swapped meshes (reference: 4 -> 16).
  double consistency_weight = 1, consistency_margin = 0.5;
  // GANs. lr is the generator's (Adam for LSGANs, RMSprop for WGANs; 1e-4 fixed unless given). The
  // discriminator's (SGD) learning rate defaults to the reference's 8e-4. The WGAN critic (RMSprop): the
  // reference preset's weight clipping at 0.01 with lr 5e-5; the default preset's gradient penalty 10, no
  // clipping, lr 1e-4 (with clipping the WGAN collapsed on the phantom: README, "The model family").
  std::optional<double> critic_lr;
  int critic_every = 1;                   // D or C stepped every this many iterations (its loss computed every one)
  std::optional<double> clip;             // WGAN weight clipping of the critic (0: none)
  std::optional<double> gradient_penalty; // WGAN-GP weight (0: none)
  // Instance noise on real and fake meshes (standardised units), annealed linearly from 1 to 0 over this
  // share of the training iterations (0: none; the reference's annealing counted samples, not iterations).
  double instance_noise = 0;
  std::vector<int> channels;             // default 32 per level, 64 at the coarsest
  std::optional<EncoderKind> encoder;    // unset: default_encoder(arch, preset)
  bool linear_generator = true;          // a linear path from the code beside the spiral generator (network.h); reference: off
  std::uint64_t seed = 1;
  int threads = 0;
  Device device = Device::Cpu;
  int checkpoint_every = 5;
  bool resume = false;
  // Data-parallel training (trainer.cpp, training_group.h): world.size processes, each taking batch_size / size
  // meshes of every batch; the result is one process's with batch_size, and a checkpoint resumes at any size.
  TrainWorld world;
  bool paper_losses = false;             // the paper's loss forms instead of the reference code's
  std::string command_line;
};

struct EpochLog {
  int epoch = 0;
  double train_total = 0, train_reconstruction = 0, train_kl = 0, train_laplacian = 0, train_le_encoder = 0,
         train_le_generator = 0, val_total = 0, val_reconstruction = 0, seconds = 0, lr = 0;
  double train_model_term = 0;  // unweighted: the DIP-VAE-I regulariser, the SD-VAE consistency, a GAN's adversarial L_G
  double train_critic = 0;      // a GAN's discriminator or critic loss (0 otherwise)
  // Mean per-mesh mean vertex distance between validation meshes and their reconstructions (template
  // units), and that divided by the validation meshes' mean distance to the mean shape.
  double val_vertex_error = 0, val_relative_error = 0;
};

// The encoder a model gets when --encoder is not given: the LED-VAE's (default preset) is the local encoder,
// whose codes are local by construction and carry a one-region change as zhat does (docs/locality.md: the
// three encoders measured); the reference preset and the baselines (vae, dip-vae-i, sd-vae) keep the
// paper's spiral encoder. Spiral for architectures without an encoder (led-ae, the GANs, linear models).
EncoderKind default_encoder(Arch arch, TrainPreset preset);

// The options of a preset (all others at their defaults).
TrainOptions preset_train_options(TrainPreset preset);

// The learning rate of iteration `iteration` (0-based) of epoch `epoch` (1-based): the step decay of
// the epoch times min(1, (g + 1) / (warmup_epochs * iterations_per_epoch)), g the global iteration.
double scheduled_learning_rate(const TrainOptions& options, int epoch, int iteration, int iterations_per_epoch);

// Early stopping on the validation loss: an epoch improves when its loss is below the best so far by
// more than 1e-3 of the best's magnitude; stop once `patience` epochs in a row have not.
class EarlyStopping {
 public:
  explicit EarlyStopping(int patience) : patience_(patience) {}
  bool update(int epoch, double val_loss);  // true when this epoch is the new best
  bool should_stop(int epoch) const { return patience_ > 0 && best_epoch_ > 0 && epoch - best_epoch_ >= patience_; }
  int best_epoch() const { return best_epoch_; }
  double best_loss() const { return best_loss_; }

 private:
  int patience_, best_epoch_ = 0;
  double best_loss_ = 0;
};

enum class StopReason { Epochs, EarlyStopping, TimeBudget };
const char* stop_reason_name(StopReason reason);  // "epochs", "early-stopping", "max-minutes"

struct CodeLocalityReport {
  double off_diagonal_share = 0, largest_leak = 0;  // largest_leak: code sd, perturbed region leak_from, codes of leak_to
  std::string leak_from, leak_to;
};

struct TrainReport {
  std::vector<EpochLog> epochs;
  int first_epoch = 1;  // > 1 when resumed
  int last_epoch = 0, best_epoch = 0;  // network.pt holds best_epoch's weights (the last without early stopping)
  StopReason stopped_by = StopReason::Epochs;
  double seconds = 0;
  int train_meshes = 0, val_meshes = 0, iterations_per_epoch = 0;
  // Validation reconstruction loss of the mean shape (the prediction X' = M), and the saved epoch's.
  double mean_shape_baseline = 0, best_val_reconstruction = 0;
  // Per region, corr(mu, zhat) and mean |mu - zhat| on the validation split with the saved weights
  // (empty for led-ae, whose mu is zhat); a warning is printed below kPoorAgreement.
  std::vector<std::pair<std::string, std::pair<double, double>>> val_code_agreement;
  static constexpr double kPoorAgreement = 0.9;
  // The off-diagonal share of mu on the validation split (validation_codes.h), LED-VAE only; a warning above
  // kLeakyLocality.
  std::optional<CodeLocalityReport> val_mu_locality;
  static constexpr double kLeakyLocality = 0.05;
  bool below_baseline() const { return best_val_reconstruction < 0.9 * mean_shape_baseline; }
};

TrainReport train_model(const std::filesystem::path& model_dir, const TrainOptions& options);

// train_log.csv: one row per epoch, the columns of EpochLog.
void write_train_log(const std::filesystem::path& file, const std::vector<EpochLog>& rows);
// model.json's "training" block: the hyper-parameters and what the run ended with.
nlohmann::json training_block(const nlohmann::json& hyperparameters, const TrainReport& report, const TrainOptions& options,
                              const std::string& weights);

// The options recorded as a checkpoint's or model.json's hyper-parameters (the inverse of what
// training records; keys absent keep the defaults). nlohmann::json::exception on a mistyped value.
TrainOptions train_options_from_hyperparameters(const nlohmann::json& hyperparameters);

}  // namespace ledvae
