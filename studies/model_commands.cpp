// train, encode and generate: option parsing and printing; the work is in encoder/ and encode.cpp.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "analysis/codes.h"
#include "analysis/errors.h"
#include "analysis/files.h"
#include "analysis/mesh_io.h"
#include "analysis/random.h"
#include "encoder/trained_model.h"
#include "encoder/trainer.h"
#include "studies/encode.h"
#include "studies/model_commands.h"
#include "studies/options.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {
// With --resume, every hyper-parameter not given on the command line is the checkpoint's (the trainer
// still refuses explicit values that differ from it, naming them).
void inherit_checkpoint_hyperparameters(const po::variables_map& vm, const fs::path& state_file, TrainOptions& t) {
  if (!fs::exists(state_file)) return;  // the trainer reports the missing checkpoint
  nlohmann::json h;
  try {
    h = nlohmann::json::parse(read_file_bytes(state_file)).at("hyperparameters");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(state_file.string() + ": not a checkpoint state (" + e.what() + ")");
  }
  auto defaulted = [&](const char* option) { return !vm.count(option) || vm[option].defaulted(); };
  if (defaulted("arch") && h.contains("arch")) t.arch = h["arch"].get<std::string>();
  if (defaulted("batch-size") && h.contains("batch_size")) t.batch_size = h["batch_size"].get<int>();
  if (defaulted("lr") && h.contains("lr")) t.lr = h["lr"].get<double>();
  if (defaulted("alpha") && h.contains("alpha")) t.alpha = h["alpha"].get<double>();
  if (defaulted("beta") && h.contains("beta")) t.beta = h["beta"].get<double>();
  if (defaulted("eta1") && h.contains("eta1")) t.eta1 = h["eta1"].get<double>();
  if (defaulted("eta2") && h.contains("eta2")) t.eta2 = h["eta2"].get<double>();
  if (defaulted("channels") && h.contains("channels")) t.channels = h["channels"].get<std::vector<int>>();
  if (defaulted("paper-losses") && h.contains("losses")) t.paper_losses = h["losses"].get<std::string>() == "paper";
  if (defaulted("seed") && h.contains("seed")) t.seed = h["seed"].get<std::uint64_t>();
  if (defaulted("lr-decay") && h.contains("lr_decay_every")) {
    t.lr_decay_every = h["lr_decay_every"].get<int>();
    t.lr_decay_factor = h["lr_decay_factor"].get<double>();
  }
  if (defaulted("epochs") && h.contains("epochs")) t.epochs = h["epochs"].get<int>();  // the interrupted run's target
}
}  // namespace

int train_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "model directory written by `ledvae prepare`")
      ("arch", po::value<std::string>()->default_value("led-vae"), "led-vae, or vae (the same network with eta1 = eta2 = 0)")
      ("epochs", po::value<int>()->default_value(40), "training epochs")
      ("batch-size", po::value<int>()->default_value(16), "meshes per batch (the last partial batch is dropped)")
      ("lr", po::value<double>()->default_value(1e-4), "Adam learning rate")
      ("lr-decay", po::value<std::string>()->default_value(""), "EVERY:FACTOR — multiply the learning rate by FACTOR every EVERY epochs (default: fixed)")
      ("alpha", po::value<double>(), "Laplacian smoothing weight (default: 50 for led-vae, 1 for vae)")
      ("beta", po::value<double>(), "KL weight (default 1e-4)")
      ("eta1", po::value<double>(), "local eigenprojection weight, encoder term (default 1)")
      ("eta2", po::value<double>(), "local eigenprojection weight, generator term (default 0.5)")
      ("channels", po::value<std::string>()->default_value(""), "channels per level, e.g. 32,32,32,64 (default: 32 per level, 64 at the coarsest)")
      ("paper-losses", po::bool_switch(), "the paper's loss forms instead of the reference code's reductions")
      ("seed", po::value<std::uint64_t>()->default_value(1), "seed of the initialisation, the shuffling and the noise")
      ("checkpoint-every", po::value<int>()->default_value(5), "epochs between checkpoints (also written at the end)")
      ("resume", po::bool_switch(), "continue from checkpoint/ with its hyper-parameters (any given must match; --epochs may grow)")
      ("threads", po::value<int>()->default_value(0), "LibTorch threads (0: all cores)")
      ("device", po::value<std::string>()->default_value("cpu"), "cpu or cuda");
  po::variables_map vm;
  if (!parse_options("train", "--model MODEL_DIR [--arch led-vae|vae] [--epochs 40] [...]",
                     "Trains the LED-VAE of a prepared model directory; writes network.pt, train_log.csv,\n"
                     "checkpoint/ and a training block in model.json.", o, args, vm))
    return 0;
  TrainOptions t;
  t.arch = vm["arch"].as<std::string>();
  t.epochs = vm["epochs"].as<int>();
  t.batch_size = vm["batch-size"].as<int>();
  t.lr = vm["lr"].as<double>();
  if (!vm["lr-decay"].as<std::string>().empty()) {
    const std::string spec = vm["lr-decay"].as<std::string>();
    if (std::sscanf(spec.c_str(), "%d:%lf", &t.lr_decay_every, &t.lr_decay_factor) != 2 || t.lr_decay_every < 1)
      throw UsageError("--lr-decay '" + spec + "': expected EVERY:FACTOR, e.g. 10:0.5");
  }
  if (vm.count("alpha")) t.alpha = vm["alpha"].as<double>();
  if (vm.count("beta")) t.beta = vm["beta"].as<double>();
  if (vm.count("eta1")) t.eta1 = vm["eta1"].as<double>();
  if (vm.count("eta2")) t.eta2 = vm["eta2"].as<double>();
  std::stringstream channels(vm["channels"].as<std::string>());
  for (std::string item; std::getline(channels, item, ',');) {
    try { t.channels.push_back(std::stoi(item)); } catch (const std::exception&) {
      throw UsageError("--channels: '" + item + "' is not an integer");
    }
  }
  t.paper_losses = vm["paper-losses"].as<bool>();
  t.seed = vm["seed"].as<std::uint64_t>();
  t.checkpoint_every = vm["checkpoint-every"].as<int>();
  t.resume = vm["resume"].as<bool>();
  t.threads = vm["threads"].as<int>();
  t.device = vm["device"].as<std::string>();
  t.command_line = command_line;
  if (t.resume) inherit_checkpoint_hyperparameters(vm, fs::path(vm["model"].as<std::string>()) / "checkpoint" / "state.json", t);
  const TrainReport r = train_model(vm["model"].as<std::string>(), t);
  const EpochLog& last = r.epochs.empty() ? EpochLog{} : r.epochs.back();
  std::printf("trained %s: %d train / %d val meshes, %d iterations per epoch, epochs %d-%d in %.1fs; "
              "last epoch train %.5f, val %.5f (reconstruction %.5f)\n",
              t.arch.c_str(), r.train_meshes, r.val_meshes, r.iterations_per_epoch, r.first_epoch, t.epochs, r.seconds,
              last.train_total, last.val_total, last.val_reconstruction);
  return 0;
}

int encode_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "trained model directory")
      ("scans", po::value<std::string>(), "folder of scans (recursive)")
      ("subjects", po::value<std::string>(), "or a subjects CSV subject,file,...")
      ("files", po::value<std::vector<std::string>>()->multitoken(), "or scan files (also accepted as plain arguments)")
      ("out", po::value<std::string>()->required(), "codes CSV to write")
      ("align", po::value<std::string>()->default_value("none"), "none, rigid (Kabsch) or similarity (Umeyama) alignment to the model's mean shape")
      ("with-sigma", po::bool_switch(), "also write the posterior standard deviations (<region>_<k>_sigma)")
      ("skip-bad", po::bool_switch(), "skip unreadable or mismatched scans, listing them in rejected.csv beside --out")
      ("template", po::value<std::string>()->default_value(""), "the scans' template: refused if it is not the model's")
      ("threads", po::value<int>()->default_value(0), "LibTorch threads (0: all cores)")
      ("device", po::value<std::string>()->default_value("cpu"), "cpu or cuda");
  po::positional_options_description positional;
  positional.add("files", -1);  // plain arguments are scan files
  po::variables_map vm;
  if (!parse_options("encode", "--model MODEL_DIR (--scans DIR | --subjects CSV | FILE...) --out codes.csv [...]",
                     "Encodes scans in template correspondence into per-region codes.", o, args, vm, &positional))
    return 0;
  std::vector<std::string> files;
  if (vm.count("files"))
    for (const auto& f : vm["files"].as<std::vector<std::string>>()) files.push_back(f);
  EncodeOptions e;
  e.model_dir = vm["model"].as<std::string>();
  const int sources = static_cast<int>(vm.count("scans")) + static_cast<int>(vm.count("subjects")) + (files.empty() ? 0 : 1);
  if (sources != 1) throw UsageError("give exactly one of --scans, --subjects or scan files");
  if (vm.count("scans")) e.scans = list_mesh_folder(vm["scans"].as<std::string>());
  else if (vm.count("subjects")) e.scans = read_subjects_csv(vm["subjects"].as<std::string>());
  else e.scans = dataset_from_files(files);
  e.out = vm["out"].as<std::string>();
  e.align = vm["align"].as<std::string>();
  e.with_sigma = vm["with-sigma"].as<bool>();
  e.skip_bad = vm["skip-bad"].as<bool>();
  e.template_file = vm["template"].as<std::string>();
  e.threads = vm["threads"].as<int>();
  e.device = vm["device"].as<std::string>();
  const EncodeReport r = encode_scans(e);
  std::printf("encoded %d scans (%d rejected) into %s in %.2fs", r.encoded, r.rejected, e.out.string().c_str(), r.seconds);
  if (e.align != "none")
    std::printf("; alignment RMS residual %.4g -> %.4g (raw units)", r.mean_residual_before, r.mean_residual_after);
  std::printf("\n");
  return 0;
}

int generate_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "trained model directory")
      ("out", po::value<std::string>()->required(), "output folder for the PLY meshes")
      ("random", po::value<int>(), "N random meshes from z ~ N(0, t^2 I)")
      ("truncation", po::value<double>()->default_value(0.8), "t, the standard deviation of random codes")
      ("seed", po::value<std::uint64_t>()->default_value(1), "seed of the random codes")
      ("codes", po::value<std::string>(), "or decode the codes of a codes CSV (one mesh per subject)")
      ("traverse", po::value<std::string>(), "or REGION[:k]: vary latent k (1-based; all of the region's when omitted) from the zero code")
      ("range", po::value<std::string>()->default_value("-3:3"), "traversal range lo:hi")
      ("steps", po::value<int>()->default_value(7), "traversal steps")
      ("colour", po::bool_switch(), "write the template's region colours into the meshes")
      ("force", po::bool_switch(), "replace a non-empty output folder")
      ("device", po::value<std::string>()->default_value("cpu"), "cpu or cuda");
  po::variables_map vm;
  if (!parse_options("generate", "--model MODEL_DIR --out DIR (--random N [--truncation 0.8] | --codes codes.csv | --traverse REGION[:k])",
                     "Decodes codes into meshes.", o, args, vm))
    return 0;
  const int modes = static_cast<int>(vm.count("random") + vm.count("codes") + vm.count("traverse"));
  if (modes != 1) throw UsageError("give exactly one of --random, --codes and --traverse");
  const auto model = TrainedModel::load(vm["model"].as<std::string>(), vm["device"].as<std::string>());
  const int latent = model->latent_size(), kappa = model->kappa();
  Eigen::MatrixXd z;
  std::vector<std::string> names;
  if (vm.count("random")) {
    const int n = vm["random"].as<int>();
    const double t = vm["truncation"].as<double>();
    if (n < 1 || !(t > 0)) throw UsageError("--random must be at least 1 and --truncation positive");
    z.resize(n, latent);
    for (int s = 0; s < n; ++s) {
      Rng rng = Rng::stream(vm["seed"].as<std::uint64_t>(), static_cast<std::uint64_t>(s));
      for (int j = 0; j < latent; ++j) z(s, j) = t * rng.normal();
      char name[32];
      std::snprintf(name, sizeof name, "random_%05d", s);
      names.push_back(name);
    }
  } else if (vm.count("codes")) {
    const Codes c = read_codes_csv(vm["codes"].as<std::string>(), model->region_names(), kappa);
    z = c.mu;
    names = c.subjects;
  } else {
    const std::string spec = vm["traverse"].as<std::string>();
    const std::string region = spec.substr(0, spec.find(':'));
    const auto& regions = model->region_names();
    const auto it = std::find(regions.begin(), regions.end(), region);
    if (it == regions.end()) throw UsageError("--traverse: no region '" + region + "'");
    const int r = static_cast<int>(it - regions.begin());
    std::vector<int> latents;
    if (spec.find(':') != std::string::npos) {
      const int k = std::stoi(spec.substr(spec.find(':') + 1));
      if (k < 1 || k > kappa) throw UsageError("--traverse: k must be between 1 and " + std::to_string(kappa));
      latents.push_back(r * kappa + k - 1);
    } else {
      for (int k = 0; k < kappa; ++k) latents.push_back(r * kappa + k);
    }
    const std::string range = vm["range"].as<std::string>();
    double lo = -3, hi = 3;
    if (std::sscanf(range.c_str(), "%lf:%lf", &lo, &hi) != 2) throw UsageError("--range '" + range + "': expected lo:hi");
    const int steps = vm["steps"].as<int>();
    if (steps < 2) throw UsageError("--steps must be at least 2");
    z = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(latents.size()) * steps, latent);
    for (size_t l = 0; l < latents.size(); ++l)
      for (int s = 0; s < steps; ++s) {
        z(static_cast<Eigen::Index>(l) * steps + s, latents[l]) = lo + (hi - lo) * s / (steps - 1);
        names.push_back("traverse_" + region + "_" + std::to_string(latents[l] - r * kappa + 1) + "_" + std::to_string(s));
      }
  }
  const std::vector<Vertices> meshes = model->generate(z);
  StagedDirectory staged(vm["out"].as<std::string>(), vm["force"].as<bool>());
  for (size_t m = 0; m < meshes.size(); ++m) {
    Mesh mesh;
    mesh.V = meshes[m];
    mesh.F = model->template_mesh().F;
    if (vm["colour"].as<bool>()) mesh.C = model->template_mesh().C;
    std::string file = names[m];
    for (char& ch : file)
      if (ch == '/' || ch == '\\') ch = '_';
    write_ply(staged.path() / (file + ".ply"), mesh);
  }
  staged.commit();
  std::printf("%zu meshes written to %s\n", meshes.size(), vm["out"].as<std::string>().c_str());
  return 0;
}

}  // namespace ledvae
