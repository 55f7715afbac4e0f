#include "encoder/model_config.h"

#include "analysis/core/enum_names.h"
#include "analysis/core/errors.h"

namespace ledvae {

// The order of the --arch message.
constexpr EnumName<Arch> kArchNames[] = {
    {Arch::LedAe, "led-ae"}, {Arch::LedVae, "led-vae"}, {Arch::Vae, "vae"},         {Arch::DipVaeI, "dip-vae-i"},
    {Arch::SdVae, "sd-vae"}, {Arch::Lsgan, "lsgan"},    {Arch::Wgan, "wgan"},       {Arch::LedLsgan, "led-lsgan"},
    {Arch::LedWgan, "led-wgan"}, {Arch::Pca, "pca"},    {Arch::PcaBundle, "pca-bundle"}};
constexpr EnumName<EncoderKind> kEncoderNames[] = {
    {EncoderKind::Spiral, "spiral"}, {EncoderKind::Local, "local"}, {EncoderKind::RegionSpiral, "region-spiral"}};
constexpr EnumName<TrainPreset> kPresetNames[] = {{TrainPreset::Default, "default"}, {TrainPreset::Reference, "reference"}};

Arch parse_arch(const std::string& name) { return parse_enum(kArchNames, name, "--arch"); }
const char* arch_name(Arch arch) { return enum_name(kArchNames, arch); }
TrainPreset parse_train_preset(const std::string& name) { return parse_enum(kPresetNames, name, "--preset"); }
EncoderKind parse_encoder_kind(const std::string& name) { return parse_enum(kEncoderNames, name, "--encoder"); }
const char* encoder_kind_name(EncoderKind kind) { return enum_name(kEncoderNames, kind); }

EncoderKind default_encoder(Arch arch, TrainPreset preset) {
  return arch == Arch::LedVae && preset == TrainPreset::Default ? EncoderKind::Local : EncoderKind::Spiral;
}

TrainOptions preset_train_options(TrainPreset preset) {
  TrainOptions o;
  o.preset = preset;
  if (preset == TrainPreset::Reference) {
    o.batch_size = 16;
    o.lr = 1e-4;
    o.lr_decay_every = 0;
    o.warmup_epochs = 0;
    o.early_stopping_patience = 0;
    o.linear_generator = false;
    o.arch = Arch::LedVae;
  }
  return o;
}

namespace {

// A linear shape model has no network and no loss weights; the channels are kept for the variation
// predictability classifier, which is the same for every model.
ModelConfig linear_model_config(const PreparedModel& model, const TrainOptions& o, int levels) {
  if (o.alpha || o.beta || o.eta1 || o.eta2 || o.encoder || o.region_mixing > 0 || o.paper_losses)
    throw UsageError(std::string("--arch ") + arch_name(o.arch) + " is fitted in closed form: --alpha, --beta, --eta1, --eta2, "
                     "--encoder, --region-mixing and --paper-losses do not apply");
  ModelConfig c;
  c.weights = {0, 0, 0, 0};
  c.shape.latent = model.manifest.at("latent_size").get<int>();
  c.shape.variational = false;
  c.shape.channels.assign(static_cast<size_t>(levels), 32);
  c.shape.channels.back() = 64;
  const int kappa = model.manifest.at("parameters").at("kappa").get<int>();
  c.hyperparameters = {{"arch", arch_name(o.arch)}, {"latent", c.shape.latent}, {"seed", o.seed},
                       {"components", o.arch == Arch::Pca ? c.shape.latent : kappa},
                       {"components_of", o.arch == Arch::Pca ? "the whole shape" : "each region"}};
  return c;
}

// A GAN: the network without logvar (its encoder is D), a critic head for the WGANs, and the reference's
// weights: alpha 10 (LED 50), eta 0.5 (LED-LSGAN) or 0.25 (LED-WGAN; default preset 3), given as --eta1.
void configure_gan(const TrainOptions& o, ModelConfig& c) {
  const bool led = o.arch == Arch::LedLsgan || o.arch == Arch::LedWgan, wgan = is_wgan_arch(o.arch);
  if (o.beta.value_or(0) != 0 || o.eta2.value_or(0) != 0 || o.encoder || o.region_mixing > 0)
    throw UsageError(std::string("--arch ") + arch_name(o.arch) + " has no encoder: --beta, --eta2, --encoder and --region-mixing do not apply");
  if (!led && o.eta1.value_or(0) != 0) throw UsageError(std::string("--arch ") + arch_name(o.arch) + " has no LE term; drop --eta1 (or use led-" + arch_name(o.arch) + ")");
  if (o.critic_every < 1) throw UsageError("--critic-every must be at least 1");
  const bool reference = o.preset == TrainPreset::Reference;
  const double clip = o.clip.value_or(reference ? 0.01 : 0.0), penalty = o.gradient_penalty.value_or(reference ? 0.0 : 10.0);
  if (clip < 0 || penalty < 0 || !(o.instance_noise >= 0 && o.instance_noise <= 1))
    throw UsageError("--clip and --gradient-penalty must be non-negative and --instance-noise in [0, 1]");
  if (!wgan && (o.gradient_penalty.value_or(0) > 0 || o.clip.value_or(0) > 0)) throw UsageError("--clip and --gradient-penalty are for the WGANs");
  if (o.early_stopping_patience > 0)
    throw UsageError("a GAN's validation loss is its discriminator's, not a measure of the model: early stopping does not apply (--early-stopping 0)");
  c.shape.variational = false;
  c.shape.critic = wgan;
  // LED-WGAN's eta: the reference's 0.25 was tuned with weight clipping; against the gradient penalty's
  // critic it left the traversals barely local on the phantom (in-region share 0.17 against the vanilla
  // WGAN's 0.09; eta 1: 0.30, eta 3: 0.37), so the default preset uses 3.
  const double led_eta = wgan ? (reference ? 0.25 : 3.0) : 0.5;
  c.weights = {o.alpha.value_or(led ? 50.0 : 10.0), 0, led ? o.eta1.value_or(led_eta) : 0.0, 0};
  c.gan.loss = wgan ? GanLoss::Wasserstein : GanLoss::LeastSquares;
  c.gan.alpha = c.weights.alpha;
  c.gan.eta = c.weights.eta1;
  c.gan.gradient_penalty = wgan ? penalty : 0.0;
  c.gan_clip = wgan ? clip : 0.0;
  c.critic_lr = o.critic_lr.value_or(wgan ? (reference ? 5e-5 : 1e-4) : 8e-4);
}

}  // namespace

ModelConfig resolve_model_config(const PreparedModel& model, const TrainOptions& o) {
  if (is_linear_arch(o.arch)) return linear_model_config(model, o, static_cast<int>(model.hierarchy.levels.size()));
  const bool led = o.arch == Arch::LedVae || o.arch == Arch::LedAe, reference = o.preset == TrainPreset::Reference;
  const bool fixed_encoder = o.arch == Arch::LedAe;
  ModelConfig c;
  c.code_source = fixed_encoder ? CodeSource::Eigenprojection : CodeSource::Encoder;
  c.weights.alpha = o.alpha.value_or(reference ? (led ? 50.0 : 1.0) : 0.0);
  c.weights.beta = fixed_encoder ? 0.0 : o.beta.value_or(1e-4);
  c.weights.eta1 = led && !fixed_encoder ? o.eta1.value_or(reference ? 1.0 : 0.5) : 0.0;
  c.weights.eta2 = led ? o.eta2.value_or(reference ? 0.5 : 0.05) : 0.0;
  if (!led && !is_gan_arch(o.arch) && (o.eta1.value_or(0) != 0 || o.eta2.value_or(0) != 0))
    throw UsageError(std::string("--arch ") + arch_name(o.arch) + " has no local eigenprojection terms; drop --eta1/--eta2");
  if (fixed_encoder && (o.eta1.value_or(0) != 0 || o.beta.value_or(0) != 0))
    throw UsageError("--arch led-ae (the default) has no encoder to train (its code is the eigenprojection): drop --eta1/--beta, "
                     "or train the LED-VAE with --arch led-vae");
  const int levels = static_cast<int>(model.hierarchy.levels.size());
  c.shape.channels = o.channels;
  if (c.shape.channels.empty()) {
    c.shape.channels.assign(static_cast<size_t>(levels), 32);
    c.shape.channels.back() = 64;
  }
  if (static_cast<int>(c.shape.channels.size()) != levels)
    throw UsageError("--channels lists " + std::to_string(c.shape.channels.size()) + " values; the model has " +
                     std::to_string(levels) + " hierarchy levels");
  c.shape.latent = model.manifest.at("latent_size").get<int>();
  c.shape.variational = true;
  if (o.encoder && o.arch == Arch::LedAe)
    throw UsageError(std::string("--encoder ") + encoder_kind_name(*o.encoder) + ": an led-ae model (the default) has no encoder "
                     "to choose (its code is the eigenprojection); the encoder is chosen for --arch led-vae, vae, dip-vae-i or sd-vae");
  const bool has_encoder = o.arch != Arch::LedAe && !is_gan_arch(o.arch);
  c.shape.encoder = has_encoder ? o.encoder.value_or(default_encoder(o.arch, o.preset)) : EncoderKind::Spiral;
  c.shape.generator = o.linear_generator ? GeneratorKind::LinearSpiral : GeneratorKind::Spiral;
  c.paper_losses = o.paper_losses;
  if (o.arch == Arch::DipVaeI) {
    c.weights.dip = o.dip_weight;
    c.weights.dip_lambda_od = o.dip_lambda_od;
    c.weights.dip_lambda_d = o.dip_lambda_d;
    c.weights.dip_covariance = o.dip_reference_covariance ? DipCovariance::Reference : DipCovariance::Batch;
  }
  if (is_gan_arch(o.arch)) configure_gan(o, c);
  if (o.arch == Arch::SdVae) {
    c.weights.consistency = o.consistency_weight;
    c.weights.margin_region = c.weights.margin_rest = o.consistency_margin;
    if (o.batch_size < 2) throw UsageError("--arch sd-vae swaps regions between the meshes of a batch: --batch-size must be at least 2");
  }
  c.hyperparameters = {{"arch", arch_name(o.arch)}, {"epochs", o.epochs}, {"batch_size", o.batch_size}, {"lr", o.lr},
                       {"alpha", c.weights.alpha}, {"beta", c.weights.beta}, {"eta1", c.weights.eta1},
                       {"eta2", c.weights.eta2}, {"channels", c.shape.channels}, {"latent", c.shape.latent},
                       {"seed", o.seed}, {"losses", o.paper_losses ? "paper" : "reference"}};
  // Recorded only when used, so that checkpoints written before these existed still resume.
  if (o.lr_decay_every > 0) {
    c.hyperparameters["lr_decay_every"] = o.lr_decay_every;
    c.hyperparameters["lr_decay_factor"] = o.lr_decay_factor;
  }
  if (o.warmup_epochs > 0) c.hyperparameters["warmup_epochs"] = o.warmup_epochs;
  if (o.early_stopping_patience > 0) c.hyperparameters["early_stopping_patience"] = o.early_stopping_patience;
  if (o.region_mixing > 0) c.hyperparameters["region_mixing"] = o.region_mixing;
  // Always recorded where there is an encoder (a model without the key predates the choice: spiral).
  if (has_encoder) c.hyperparameters["encoder"] = encoder_kind_name(c.shape.encoder);
  if (o.linear_generator) c.hyperparameters["generator"] = "linear-spiral";
  if (o.arch == Arch::DipVaeI)
    c.hyperparameters["dip"] = {{"weight", o.dip_weight}, {"lambda_od", o.dip_lambda_od}, {"lambda_d", o.dip_lambda_d},
                                {"covariance", o.dip_reference_covariance ? "reference" : "batch"}};
  if (o.arch == Arch::SdVae) c.hyperparameters["consistency"] = {{"weight", o.consistency_weight}, {"margin", o.consistency_margin}};
  if (is_gan_arch(o.arch))
    c.hyperparameters["gan"] = {{"critic_lr", c.critic_lr}, {"critic_every", o.critic_every}, {"clip", c.gan_clip},
                                {"gradient_penalty", c.gan.gradient_penalty}, {"instance_noise", o.instance_noise}};
  return c;
}

namespace {
Arch parse_arch_or_input_error(const nlohmann::json& recorded) {
  try {
    return parse_arch(recorded.get<std::string>());
  } catch (const UsageError& e) {
    throw InputError(std::string("recorded hyper-parameters: ") + e.what());
  }
}
}  // namespace

TrainOptions train_options_from_hyperparameters(const nlohmann::json& h) {
  TrainOptions o;
  o.arch = Arch::LedVae;  // absent: the only model of the first formats
  if (h.contains("arch")) o.arch = parse_arch_or_input_error(h["arch"]);
  if (h.contains("epochs")) o.epochs = h["epochs"].get<int>();
  if (h.contains("batch_size")) o.batch_size = h["batch_size"].get<int>();
  if (h.contains("lr")) o.lr = h["lr"].get<double>();
  // Absent: not used by that run (see resolve_model_config).
  o.lr_decay_every = h.value("lr_decay_every", 0);
  if (h.contains("lr_decay_factor")) o.lr_decay_factor = h["lr_decay_factor"].get<double>();
  o.warmup_epochs = h.value("warmup_epochs", 0);
  o.early_stopping_patience = h.value("early_stopping_patience", 0);
  o.region_mixing = h.value("region_mixing", 0.0);
  if (o.arch != Arch::LedAe && !is_gan_arch(o.arch) && !is_linear_arch(o.arch)) {
    try {
      o.encoder = parse_encoder_kind(h.value("encoder", std::string("spiral")));
    } catch (const UsageError& e) {
      throw InputError(std::string("recorded hyper-parameters: ") + e.what());
    }
  }
  o.linear_generator = h.value("generator", std::string("spiral")) == "linear-spiral";
  if (h.contains("alpha")) o.alpha = h["alpha"].get<double>();
  if (h.contains("beta")) o.beta = h["beta"].get<double>();
  if (h.contains("eta1")) o.eta1 = h["eta1"].get<double>();
  if (h.contains("eta2")) o.eta2 = h["eta2"].get<double>();
  if (h.contains("channels")) o.channels = h["channels"].get<std::vector<int>>();
  if (h.contains("seed")) o.seed = h["seed"].get<std::uint64_t>();
  if (h.contains("losses")) o.paper_losses = h["losses"].get<std::string>() == "paper";
  if (h.contains("dip")) {
    const nlohmann::json& d = h["dip"];
    o.dip_weight = d.at("weight").get<double>();
    o.dip_lambda_od = d.at("lambda_od").get<double>();
    o.dip_lambda_d = d.at("lambda_d").get<double>();
    o.dip_reference_covariance = d.at("covariance").get<std::string>() == "reference";
  }
  if (h.contains("gan")) {
    const nlohmann::json& g = h["gan"];
    o.critic_lr = g.at("critic_lr").get<double>();
    o.critic_every = g.at("critic_every").get<int>();
    o.clip = g.at("clip").get<double>();
    o.gradient_penalty = g.at("gradient_penalty").get<double>();
    o.instance_noise = g.at("instance_noise").get<double>();
  }
  if (h.contains("consistency")) {
    o.consistency_weight = h["consistency"].at("weight").get<double>();
    o.consistency_margin = h["consistency"].at("margin").get<double>();
  }
  return o;
}

ModelConfig model_config_from_manifest(const PreparedModel& model, const std::filesystem::path& model_dir) {
  if (!model.manifest.contains("training"))
    throw InputError(ModelDirectory(model_dir).manifest_file().string() + ": the model has not been trained (run `ledvae train`)");
  try {
    const nlohmann::json& t = model.manifest.at("training");
    const bool linear = t.contains("arch") && t["arch"].is_string() && is_linear_arch(parse_arch_or_input_error(t["arch"]));
    for (const char* key : {"arch", "epochs", "batch_size", "lr", "alpha", "beta", "channels", "seed", "losses", "latent"})
      if (!t.contains(key) && (!linear || std::string(key) == "latent")) throw InputError(ModelDirectory(model_dir).manifest_file().string() + ": training block without '" + key + "'");
    TrainOptions o = train_options_from_hyperparameters(t);
    if (o.arch == Arch::Vae || o.arch == Arch::DipVaeI || o.arch == Arch::SdVae) o.eta1 = o.eta2 = std::nullopt;
    if (o.arch == Arch::LedAe) o.eta1 = o.beta = std::nullopt;
    if (is_gan_arch(o.arch)) {
      o.beta = o.eta2 = std::nullopt;
      if (o.arch == Arch::Lsgan || o.arch == Arch::Wgan) o.eta1 = std::nullopt;
    }
    ModelConfig c = resolve_model_config(model, o);
    if (t.at("latent").get<int>() != c.shape.latent)
      throw InputError(ModelDirectory(model_dir).manifest_file().string() + ": training latent size differs from the region table");
    return c;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(ModelDirectory(model_dir).manifest_file().string() + ": malformed training block: " + e.what());
  }
}

}  // namespace ledvae
