#include "encoder/model_config.h"

#include "analysis/errors.h"

namespace ledvae {

ModelConfig resolve_model_config(const PreparedModel& model, const TrainOptions& o) {
  if (o.arch != "led-vae" && o.arch != "vae") throw UsageError("--arch '" + o.arch + "': expected led-vae or vae");
  const bool led = o.arch == "led-vae";
  ModelConfig c;
  c.weights.alpha = o.alpha.value_or(led ? 50.0 : 1.0);
  c.weights.beta = o.beta.value_or(1e-4);
  c.weights.eta1 = led ? o.eta1.value_or(1.0) : 0.0;
  c.weights.eta2 = led ? o.eta2.value_or(0.5) : 0.0;
  if (!led && (o.eta1.value_or(0) != 0 || o.eta2.value_or(0) != 0))
    throw UsageError("--arch vae has no local eigenprojection terms; drop --eta1/--eta2");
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
  c.paper_losses = o.paper_losses;
  c.hyperparameters = {{"arch", o.arch}, {"epochs", o.epochs}, {"batch_size", o.batch_size}, {"lr", o.lr},
                       {"alpha", c.weights.alpha}, {"beta", c.weights.beta}, {"eta1", c.weights.eta1},
                       {"eta2", c.weights.eta2}, {"channels", c.shape.channels}, {"latent", c.shape.latent},
                       {"seed", o.seed}, {"losses", o.paper_losses ? "paper" : "reference"}};
  if (o.lr_decay_every > 0) {  // recorded only when used, so that older checkpoints still resume
    c.hyperparameters["lr_decay_every"] = o.lr_decay_every;
    c.hyperparameters["lr_decay_factor"] = o.lr_decay_factor;
  }
  return c;
}

ModelConfig model_config_from_manifest(const PreparedModel& model, const std::filesystem::path& model_dir) {
  if (!model.manifest.contains("training"))
    throw InputError((model_dir / "model.json").string() + ": the model has not been trained (run `ledvae train`)");
  try {
    const nlohmann::json& t = model.manifest.at("training");
    TrainOptions o;
    o.arch = t.at("arch").get<std::string>();
    o.epochs = t.at("epochs").get<int>();
    o.batch_size = t.at("batch_size").get<int>();
    o.lr = t.at("lr").get<double>();
    o.alpha = t.at("alpha").get<double>();
    o.beta = t.at("beta").get<double>();
    if (o.arch == "led-vae") {
      o.eta1 = t.at("eta1").get<double>();
      o.eta2 = t.at("eta2").get<double>();
    }
    o.channels = t.at("channels").get<std::vector<int>>();
    o.seed = t.at("seed").get<std::uint64_t>();
    o.paper_losses = t.at("losses").get<std::string>() == "paper";
    ModelConfig c = resolve_model_config(model, o);
    if (t.at("latent").get<int>() != c.shape.latent)
      throw InputError((model_dir / "model.json").string() + ": training latent size differs from the region table");
    return c;
  } catch (const nlohmann::json::exception& e) {
    throw InputError((model_dir / "model.json").string() + ": malformed training block: " + e.what());
  }
}

}  // namespace ledvae
