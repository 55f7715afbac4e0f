// The commands that run a network: train, encode, generate, evaluate, edit.
#include <unistd.h>

#include <climits>
#include <cstdio>
#include <cstdlib>

#include <nlohmann/json.hpp>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/process_group.h"
#include "analysis/core/progress.h"
#include "analysis/shape/model_directory.h"
#include "cli/command_options.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "encoder/trained_model.h"
#include "encoder/train_settings.h"
#include "encoder/trainer.h"
#include "studies/edit.h"
#include "workflows/encode.h"
#include "workflows/evaluate.h"
#include "workflows/generate.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

// Under mpirun without MASTER_ADDR: rank 0 tells the others its host name over MPI.
std::string mpi_master_host() {
  if (!launched_by_mpirun() || !built_with_mpi())
    throw UsageError("--distributed: no master address: set MASTER_ADDR (and MASTER_PORT, default 29500) to rank 0's host, or give --master");
  const ProcessGroup& world = ProcessGroup::world();
  char name[HOST_NAME_MAX + 1] = {};
  gethostname(name, sizeof name - 1);
  if (world.rank() == 0) {
    for (int to = 1; to < world.size(); ++to) world.send(to, name, "sending rank 0's host name");
    return name;
  }
  return world.receive(0, "waiting for rank 0's host name");
}

// --world-size, --rank and --master, or --distributed's launcher environment.
TrainWorld train_world(const po::variables_map& vm) {
  TrainWorld world;
  if (vm["distributed"].as<bool>()) {
    if (vm.count("world-size") || vm.count("rank"))
      throw UsageError("--distributed takes the world size and rank from the launcher's environment: leave out --world-size and --rank");
    world = train_world_from_environment([](const char* name) { return std::getenv(name); }, mpi_master_host);
  } else if (vm.count("world-size")) {
    world.size = vm["world-size"].as<int>();
    if (world.size < 1) throw UsageError("--world-size must be at least 1");
    if (world.size > 1 && !vm.count("rank")) throw UsageError("--world-size " + std::to_string(world.size) + " needs --rank (0 to " + std::to_string(world.size - 1) + ")");
    world.rank = vm.count("rank") ? vm["rank"].as<int>() : 0;
    if (world.rank < 0 || world.rank >= world.size)
      throw UsageError("--rank " + std::to_string(world.rank) + ": expected 0 to " + std::to_string(world.size - 1));
  } else if (vm.count("rank")) {
    throw UsageError("--rank needs --world-size");
  }
  if (vm.count("master")) parse_master_address(vm["master"].as<std::string>(), "--master", world);
  world.timeout_minutes = vm["timeout-minutes"].as<double>();
  if (!(world.timeout_minutes > 0)) throw UsageError("--timeout-minutes must be positive");
  return world;
}

}  // namespace

TrainOptions train_options(const po::variables_map& vm, const std::string& command_line) {
  TrainOptions t = preset_train_options(parse_train_preset(vm["preset"].as<std::string>()));
  if (vm.count("arch")) t.arch = parse_arch(vm["arch"].as<std::string>());
  t.epochs = vm["epochs"].as<int>();
  if (vm.count("max-minutes")) t.max_minutes = vm["max-minutes"].as<double>();
  if (vm.count("batch-size")) t.batch_size = vm["batch-size"].as<int>();
  if (vm.count("lr")) t.lr = vm["lr"].as<double>();
  if (vm.count("lr-decay")) {
    if (vm["lr-decay"].as<std::string>() == "0") t.lr_decay_every = 0;
    else std::tie(t.lr_decay_every, t.lr_decay_factor) = parse_every_factor(vm["lr-decay"].as<std::string>(), "--lr-decay");
  }
  if (vm.count("warmup-epochs")) t.warmup_epochs = vm["warmup-epochs"].as<int>();
  if (vm.count("early-stopping")) t.early_stopping_patience = vm["early-stopping"].as<int>();
  if (vm.count("region-mixing")) t.region_mixing = vm["region-mixing"].as<double>();
  if (vm.count("encoder")) t.encoder = parse_encoder_kind(vm["encoder"].as<std::string>());
  if (vm.count("generator")) t.linear_generator = choice_option(vm, "generator", {"linear-spiral", "spiral"}) == "linear-spiral";
  if (vm.count("alpha")) t.alpha = vm["alpha"].as<double>();
  if (vm.count("beta")) t.beta = vm["beta"].as<double>();
  if (vm.count("eta1")) t.eta1 = vm["eta1"].as<double>();
  if (vm.count("eta2")) t.eta2 = vm["eta2"].as<double>();
  t.channels = parse_int_list(vm["channels"].as<std::string>(), "--channels", 1, true);
  t.dip_weight = vm["dip-weight"].as<double>();
  t.dip_lambda_od = vm["dip-lambda-od"].as<double>();
  t.dip_lambda_d = vm["dip-lambda-d"].as<double>();
  t.dip_reference_covariance = choice_option(vm, "dip-covariance", {"batch", "reference"}) == "reference";
  t.consistency_weight = vm["consistency-weight"].as<double>();
  t.consistency_margin = vm["consistency-margin"].as<double>();
  if (vm.count("critic-lr")) t.critic_lr = vm["critic-lr"].as<double>();
  t.critic_every = vm["critic-every"].as<int>();
  if (vm.count("clip")) t.clip = vm["clip"].as<double>();
  if (vm.count("gradient-penalty")) t.gradient_penalty = vm["gradient-penalty"].as<double>();
  t.instance_noise = vm["instance-noise"].as<double>();
  t.paper_losses = vm["paper-losses"].as<bool>();
  t.seed = vm["seed"].as<std::uint64_t>();
  t.checkpoint_every = vm["checkpoint-every"].as<int>();
  t.resume = vm["resume"].as<bool>();
  t.world = train_world(vm);
  set_runtime_options(vm, t);
  t.command_line = command_line;
  TrainSettings given;
  for (TrainSetting setting : all_train_settings()) {
    const char* option = train_setting_option(setting);
    if (vm.count(option) && !vm[option].defaulted()) given.insert(setting);
  }
  return resolve_train_options(t, given, vm["model"].as<std::string>());
}


po::options_description train_option_table() {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "model directory written by `ledvae prepare`")
      ("arch", po::value<std::string>(), "led-ae (default; beyond the paper): the code is the local eigenprojection itself "
       "(mu = zhat exactly, no KL) and only the generator is trained, so the codes are local by construction and the model "
       "learns in an epoch; led-vae: the paper's LED-VAE (the reference preset's); vae: the same network with eta1 = eta2 = 0; "
       "dip-vae-i: the VAE with the DIP-VAE-I covariance regulariser (--dip-*); sd-vae: the swap-disentangled VAE "
       "(--consistency-*), about B times the cost per iteration; lsgan, wgan: the spiral generator against a spiral "
       "discriminator or critic (no encoder: encode fits each code); led-lsgan, led-wgan: with the LE term on the generator "
       "(eta1: 0.5, 0.25); pca: one PCA of the training shapes with latent-size components (whitened codes, fitted in seconds); pca-bundle: one "
       "PCA per region with kappa components each, other vertices at the mean (the paper's baseline; discontinuous at the "
       "region borders)")
      ("preset", po::value<std::string>()->default_value("default"),
       "default: settings that converge on a CPU budget (led-ae, linear-spiral generator, lr 1e-3, warm-up 1 epoch, "
       "halving every 10, batch 4, alpha 0, eta1 0.5, eta2 0.05, early stopping 5); reference: the authors' (led-vae, spiral "
       "generator, lr 1e-4 fixed, batch 16, alpha 50 (vae 1), eta1 1, eta2 0.5, no early stopping). Options given below "
       "override the preset")
      ("epochs", po::value<int>()->default_value(40), "most training epochs (early stopping and --max-minutes may end sooner)")
      ("max-minutes", po::value<double>(), "wall-clock budget: no epoch is started that would end past it; a checkpoint is written")
      ("batch-size", po::value<int>(), "meshes per batch, the last partial batch dropped (preset: 4; reference 16)")
      ("lr", po::value<double>(), "Adam learning rate (preset: 1e-3; reference 1e-4)")
      ("lr-decay", po::value<std::string>(), "EVERY:FACTOR — multiply the learning rate by FACTOR every EVERY epochs, or 0 for a fixed rate (preset: 10:0.5; reference fixed)")
      ("warmup-epochs", po::value<int>(), "epochs over which the learning rate ramps up linearly (preset: 1; reference 0)")
      ("early-stopping", po::value<int>(), "stop after this many epochs without a better validation loss and keep the best epoch's weights; 0: never (preset: 5; reference 0)")
      ("encoder", po::value<std::string>(), "the network of mu. local (beyond the paper; led-vae's default): one linear map "
       "per region from that region's own vertices, so that a region's mu depends on nothing else; region-spiral (beyond the "
       "paper): the paper's spiral convolutions and pooling on each region's own vertices, one code head per region (as local, "
       "and reconstructs better, but its codes carried a one-region change less reliably: docs/locality.md); spiral: the "
       "paper's encoder over the whole mesh, whose codes borrow from correlated neighbours (the reference preset's and the "
       "baselines' default)")
      ("generator", po::value<std::string>(), "linear-spiral (beyond the paper): a linear map from the code to every vertex "
       "plus the paper's spiral generator, which learns what is not linear (reaches the eigenprojections' linear read-out in "
       "a few epochs); spiral: the paper's generator alone (preset: linear-spiral; reference spiral)")
      ("region-mixing", po::value<double>(), "share of training batches whose regions are swapped between meshes (blended "
       "over each region's border), so that the encoder cannot borrow a region's code from correlated neighbours (default 0)")
      ("alpha", po::value<double>(), "Laplacian smoothing weight (preset: 0; reference 50 for led-vae, 1 for vae)")
      ("beta", po::value<double>(), "KL weight (default 1e-4)")
      ("eta1", po::value<double>(), "local eigenprojection weight, encoder term (preset: 0.5; reference 1)")
      ("eta2", po::value<double>(), "local eigenprojection weight, generator term (preset: 0.05; reference 0.5)")
      ("channels", po::value<std::string>()->default_value(""), "channels per level, e.g. 32,32,32,64 (default: 32 per level, 64 at the coarsest)")
      ("dip-weight", po::value<double>()->default_value(1), "dip-vae-i: weight of the DIP regulariser")
      ("dip-lambda-od", po::value<double>()->default_value(10), "dip-vae-i: weight of the squared off-diagonal covariances")
      ("dip-lambda-d", po::value<double>()->default_value(100), "dip-vae-i: weight of the squared diagonal deviations from 1")
      ("dip-covariance", po::value<std::string>()->default_value("batch"), "dip-vae-i: batch: the covariance of mu over the "
       "batch (the standard definition, divided by B); reference: the authors' code's (mu centred over its latents, not "
       "divided by B)")
      ("consistency-weight", po::value<double>()->default_value(1), "sd-vae: weight of the latent consistency of swapped meshes "
       "(each batch of B meshes becomes B^2 with one region swapped between every pair; reference batch 4)")
      ("consistency-margin", po::value<double>()->default_value(0.5), "sd-vae: margin of both consistency hinges")
      ("critic-lr", po::value<double>(), "GANs: learning rate of the discriminator (SGD; default 8e-4) or critic (RMSprop; "
       "preset 1e-4, reference 5e-5); --lr is the generator's (Adam for LSGANs, RMSprop for WGANs; default 1e-4, fixed)")
      ("critic-every", po::value<int>()->default_value(1), "GANs: step the discriminator or critic every this many iterations")
      ("clip", po::value<double>(), "WGANs: clamp every critic weight to [-c, c] before its loss, as the reference does "
       "(preset 0: none, reference 0.01)")
      ("gradient-penalty", po::value<double>(), "WGANs: weight of the WGAN-GP gradient penalty on interpolated meshes "
       "(preset 10; reference 0: weight clipping instead, which collapsed on our CPU budgets)")
      ("instance-noise", po::value<double>()->default_value(0), "GANs: Gaussian noise on real and fake meshes (standardised "
       "units), annealed from 1 to 0 over this share of the training iterations (0: none)")
      ("paper-losses", po::bool_switch(), "the paper's loss forms instead of the reference code's reductions")
      ("seed", po::value<std::uint64_t>()->default_value(1), "seed of the initialisation, the shuffling and the noise")
      ("checkpoint-every", po::value<int>()->default_value(5), "epochs between checkpoints (also written at the end)")
      ("resume", po::bool_switch(), "continue from checkpoint/ with its hyper-parameters (any given must match; --epochs may grow)")
      ("world-size", po::value<int>(), "data-parallel training over this many processes (ranks), on one machine or many: every "
       "batch of --batch-size meshes (a multiple of it) is shared equally among the ranks and their gradients are averaged, so "
       "the weights are those of one process with that batch; rank 0 writes the model directory, which every rank reads (a "
       "shared folder on a cluster). Not for dip-vae-i, sd-vae and the PCA models. A checkpoint resumes at any world size")
      ("rank", po::value<int>(), "this process's rank, 0 to --world-size - 1")
      ("master", po::value<std::string>(), "HOST:PORT where rank 0 listens for the others (default 127.0.0.1:29500; rank 0's "
       "host name or address on a cluster)")
      ("distributed", po::bool_switch(), "take the world size, rank and master from the launcher's environment: mpirun "
       "(OMPI_COMM_WORLD_*, PMI_*), srun (SLURM_NTASKS, SLURM_PROCID, the node list's first host), torchrun (WORLD_SIZE, "
       "RANK); MASTER_ADDR and MASTER_PORT override the master. E.g. `mpirun -n 4 ledvae train --model M --distributed`")
      ("timeout-minutes", po::value<double>()->default_value(10), "with several ranks: how long a rank waits for the others "
       "(at the start and in every exchange) before it stops with exit 6");
  add_threads_option(o, "LibTorch threads (0: all cores)");
  add_device_option(o);
  return o;
}

int train_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o = train_option_table();
  po::variables_map vm;
  if (!parse_options("train", "--model MODEL_DIR [--arch ARCH] [--epochs 40] [...]",
                     "Trains the generative model of a prepared model directory (led-ae by default, the paper's\n"
                     "LED-VAE with --arch led-vae); writes network.pt, train_log.csv,\n"
                     "checkpoint/ and a training block in model.json.", o, args, vm))
    return 0;
  const TrainOptions t = train_options(vm, command_line);
  if (t.world.rank > 0) set_progress_enabled(false);  // rank 0 shows the progress of all
  const TrainReport r = train_model(vm["model"].as<std::string>(), t);
  if (t.world.rank > 0) return 0;
  const EpochLog& last = r.epochs.empty() ? EpochLog{} : r.epochs.back();
  std::printf("trained %s: %d train / %d val meshes, %d iterations per epoch, epochs %d-%d in %.1fs (stopped by %s); "
              "last epoch train %.5f, val %.5f; %s holds epoch %d",
              arch_name(t.arch), r.train_meshes, r.val_meshes, r.iterations_per_epoch, r.first_epoch, r.last_epoch, r.seconds,
              stop_reason_name(r.stopped_by), last.train_total, last.val_total,
              is_linear_arch(t.arch) ? ModelDirectory::linear_model_name() : ModelDirectory::weights_name(), r.best_epoch);
  if (is_gan_arch(t.arch)) std::printf(" (a GAN: the val loss is its critic's; it reconstructs through fitted codes)\n");
  else std::printf(", validation reconstruction %.3f of the mean shape's\n", r.mean_shape_baseline > 0 ? r.best_val_reconstruction / r.mean_shape_baseline : 0.0);
  return 0;
}

po::options_description encode_option_table() {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "model directory (prepared; trained for --codes mu)")
      ("codes", po::value<std::string>()->default_value("eigenprojection"),
       "eigenprojection: the exact standardised local eigenprojections (closed form, a region's code depends on its "
       "vertices only; what the studies should read); mu: the trained encoder's posterior mean (an led-ae model's mu is "
       "its eigenprojection)")
      ("scans", po::value<std::string>(), "folder of scans (recursive)")
      ("subjects", po::value<std::string>(), "or a subjects CSV subject,file,...")
      ("files", po::value<std::vector<std::string>>()->multitoken(), "or scan files (also accepted as plain arguments)")
      ("out", po::value<std::string>()->required(), "codes CSV to write")
      ("align", po::value<std::string>()->default_value("model"), "model: what the model was prepared with (rigid after prepare --align-training procrustes, else none); or none, rigid (Kabsch) or similarity (Umeyama) alignment to the model's mean shape")
      ("with-sigma", po::bool_switch(), "also write the posterior standard deviations (<region>_<k>_sigma; --codes mu)")
      ("skip-bad", po::bool_switch(), "skip unreadable, mismatched or out-of-distribution scans, listing them in rejected.csv beside --out")
      ("allow-outliers", po::bool_switch(), "encode scans that look out of distribution (wrong units, far from every training mesh, codes beyond 10 sd) instead of refusing them; the screening column marks them")
      ("template", po::value<std::string>()->default_value(""), "the scans' template: refused if it is not the model's")
      ("register", po::bool_switch(), "the scans are raw (any topology, holes, any pose; also STL): register each into the "
       "template's correspondence first, as `ledvae register` does with its defaults (prior+normal for a trained model, nicp "
       "for a prepared one), then encode it; --align is not used");
  add_study_scan_unit_option(o);
  add_threads_option(o, "LibTorch threads (0: all cores)");
  add_device_option(o);
  return o;
}

EncodeOptions encode_options(const po::variables_map& vm) {
  EncodeOptions e;
  e.model_dir = vm["model"].as<std::string>();
  const bool raw = vm["register"].as<bool>();
  e.out = vm["out"].as<std::string>();
  e.codes = parse_code_kind(vm["codes"].as<std::string>());
  e.align = parse_align_option(vm["align"].as<std::string>());
  e.with_sigma = vm["with-sigma"].as<bool>();
  e.skip_bad = vm["skip-bad"].as<bool>();
  e.allow_outliers = vm["allow-outliers"].as<bool>();
  e.template_file = vm["template"].as<std::string>();
  if (raw) e.registration = RegisterOptions();
  apply_study_scan_unit_option(vm, e.registration);
  set_runtime_options(vm, e);
  return e;
}

int encode_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o = encode_option_table();
  po::positional_options_description positional;
  positional.add("files", -1);  // plain arguments are scan files
  po::variables_map vm;
  if (!parse_options("encode", "--model MODEL_DIR (--scans DIR | --subjects CSV | FILE...) --out codes.csv [...]",
                     "Encodes scans in template correspondence into per-region codes; the CSV's code_kind column\n"
                     "says which codes it holds, and the studies record it. Under `mpirun -n R` the ranks share the\n"
                     "scans (scan i read, or registered with --register, by rank i mod R) and rank 0 encodes and writes\n"
                     "what one process writes.", o, args, vm, &positional))
    return 0;
  const std::vector<std::string> files = vm.count("files") ? vm["files"].as<std::vector<std::string>>() : std::vector<std::string>();
  const int sources = static_cast<int>(vm.count("scans")) + static_cast<int>(vm.count("subjects")) + (files.empty() ? 0 : 1);
  if (sources != 1) throw UsageError("give exactly one of --scans, --subjects or scan files");
  EncodeOptions e = encode_options(vm);
  const bool raw = vm["register"].as<bool>();
  if (vm.count("scans")) e.scans = list_mesh_folder(vm["scans"].as<std::string>(), raw);
  else if (vm.count("subjects")) e.scans = read_subjects_csv(vm["subjects"].as<std::string>());
  else e.scans = dataset_from_files(files);
  const EncodeReport r = encode_scans(e);
  if (r.rank != 0) return 0;
  std::printf("encoded %d scans (%d rejected) into %s (%s codes) in %.2fs", r.encoded, r.rejected, e.out.string().c_str(),
              code_kind_name(e.codes), r.seconds);
  if (r.fitted_codes)
    std::printf("; a GAN has no encoder: each code was fitted to its mesh by %d Adam steps on z (lr %g, from z = 0)",
                TrainedModel::kGanFitSteps, TrainedModel::kGanFitRate);
  if (r.registration_warnings > 0) std::printf("; %d registered with a poor-fit warning", r.registration_warnings);
  if (r.unusual + r.outliers_allowed > 0)
    std::printf("; screening: %d unusual, %d outliers allowed (see the screening column)", r.unusual, r.outliers_allowed);
  if (r.align != AlignMode::None)
    std::printf("; alignment RMS residual %.4g -> %.4g (raw units)", r.mean_residual_before, r.mean_residual_after);
  std::printf("\n");
  return 0;
}

namespace {

void set_traversal(const po::variables_map& vm, GenerateOptions& g) {
  const std::string spec = vm["traverse"].as<std::string>();
  const size_t colon = spec.find(':');
  g.mode = GenerateMode::Traverse;
  g.region = spec.substr(0, colon);
  g.latent = colon == std::string::npos ? 0 : parse_int(spec.substr(colon + 1), "--traverse k");
  if (colon != std::string::npos && g.latent < 1) throw UsageError("--traverse: k must be at least 1");
  std::tie(g.lo, g.hi) = parse_range(vm["range"].as<std::string>(), "--range");
  g.steps = vm["steps"].as<int>();
}

}  // namespace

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
      ("colour", po::bool_switch(), "write the template's region colours into the meshes");
  add_force_option(o, "replace a non-empty output folder");
  add_device_option(o);
  po::variables_map vm;
  if (!parse_options("generate", "--model MODEL_DIR --out DIR (--random N [--truncation 0.8] | --codes codes.csv | --traverse REGION[:k])",
                     "Decodes codes into meshes.", o, args, vm))
    return 0;
  if (vm.count("random") + vm.count("codes") + vm.count("traverse") != 1)
    throw UsageError("give exactly one of --random, --codes and --traverse");
  GenerateOptions g;
  g.model_dir = vm["model"].as<std::string>();
  g.out = vm["out"].as<std::string>();
  if (vm.count("random")) {
    g.mode = GenerateMode::Random;
    g.random = vm["random"].as<int>();
  } else if (vm.count("codes")) {
    g.mode = GenerateMode::Codes;
    g.codes = vm["codes"].as<std::string>();
  } else {
    set_traversal(vm, g);
  }
  g.truncation = vm["truncation"].as<double>();
  g.seed = vm["seed"].as<std::uint64_t>();
  g.colour = vm["colour"].as<bool>();
  g.force = vm["force"].as<bool>();
  g.device = device_option(vm);
  const GenerateResult r = run_generate(g);
  std::printf("%zu meshes written to %s\n", r.names.size(), g.out.string().c_str());
  return 0;
}

namespace {

// --points: a count, or "all" (0: every vertex).
int points_option(const std::string& text) {
  if (text == "all") return 0;
  std::size_t used = 0;
  long value = -1;
  try {
    value = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || value < 1 || value > 1000000) throw UsageError("--points must be a count from 1 to 1000000 or 'all', not '" + text + "'");
  return static_cast<int>(value);
}

void print_generation(const GenerationScores& g) {
  std::printf("generation (%lld samples against %lld references, %s points per cloud%s, %.1f s):\n", g.samples, g.references,
              g.points == 0 ? "all" : std::to_string(g.points).c_str(), g.reference_protocol ? ", the authors' protocol" : "", g.seconds);
  std::printf("  MMD-CD %.6g %s   COV %.1f %%   1-NNA %.1f %% (delta %.1f %%)   JSD %.6g\n", g.mmd, g.chamfer_unit.c_str(),
              100 * g.coverage, 100 * g.one_nna, g.one_nna_delta_percent, g.jsd);
}

void write_json_option(const po::variables_map& vm, const nlohmann::json& j) {
  const std::string json = vm["json"].as<std::string>();
  if (!json.empty()) write_file_atomically(json, [&](std::ostream& out) { out << write_json_text(j); });
}

// evaluate --samples DIR --reference DIR: two folders of meshes scored against each other.
int evaluate_folders(const po::variables_map& vm, GenerationScoreOptions g) {
  if (vm.count("model")) throw UsageError("--samples/--reference score two folders without a model; leave out --model");
  if (!vm.count("samples") || !vm.count("reference")) throw UsageError("--samples and --reference go together");
  if (const std::optional<double> mm = mm_per_unit_option(vm)) {
    g.mm_per_unit = *mm;
    g.unit = "mm";
  }
  const std::vector<Vertices> samples = read_mesh_folder_vertices(vm["samples"].as<std::string>());
  const std::vector<Vertices> references = read_mesh_folder_vertices(vm["reference"].as<std::string>());
  const GenerationScores scores = score_generation(samples, references, g);
  print_generation(scores);
  write_json_option(vm, generation_scores_json(scores));
  return 0;
}

}  // namespace

int evaluate_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>(), "trained model directory")
      ("split", po::value<std::string>()->default_value("test"), "train, val or test meshes of the model's dataset")
      ("factors", po::value<std::string>()->default_value(""), "factors.csv of a synthetic population (ledvae synth): "
       "canonical correlations per region, MIG, DCI and DCI on region blocks")
      ("generation", po::bool_switch(), "also the generation metrics: as many samples z ~ N(0, I) as the split has meshes, "
       "against them: MMD-CD, COV, 1-NNA, JSD (Chamfer distances squared, in mm^2 when the unit is known)")
      ("points", po::value<std::string>()->default_value("2048"), "points per cloud for the generation metrics, drawn with "
       "replacement from the vertices (the same indices for the generated and reference mesh of one batch position, "
       "as the authors' code does); 'all': every vertex, no randomness")
      ("reference-protocol", po::bool_switch(), "the generation metrics as the authors' code computes them (MMD/COV roles "
       "swapped, 1-NNA cross block transposed, JSD and Chamfer on raw units without normalisation), to compare with the "
       "paper's Table 1")
      ("vp", po::bool_switch(), "also the variation predictability: a fresh spiral encoder learns which latent changed "
       "from G(z1) - G(z2) (the paper's protocol: 10,000 pairs, 10 % to train on, 5 epochs, lr 1e-4, 3 splits)")
      ("vp-protocol", po::value<std::string>()->default_value("paper"), "paper, or code: the authors' code's 100 epochs, 1 % to "
       "train on and the best test accuracy over the epochs it evaluates (its n/(n-1) accuracy bug left out)")
      ("vp-pairs", po::value<int>()->default_value(10000), "pairs of codes for the VP")
      ("diversity-pairs", po::value<long long>()->default_value(10000), "pairs of random samples for the diversity "
       "(the authors: 500 x 20); 0 skips it")
      ("specificity-samples", po::value<int>()->default_value(100), "random samples for the specificity (the distance "
       "to the nearest training mesh); 0 skips it")
      ("samples", po::value<std::string>(), "without --model: a folder of generated meshes to score against --reference")
      ("reference", po::value<std::string>(), "without --model: a folder of reference meshes (the same template's "
       "correspondence as --samples)")
      ("json", po::value<std::string>()->default_value(""), "also write the figures to this JSON file")
      ("retest-noise-mm", po::value<double>(), "also encode every mesh again with this Gaussian noise (mm per coordinate; "
       "0.2 is what clinical cameras specify) and report the shift of the codes in their standard deviations")
      ("seed", po::value<std::uint64_t>()->default_value(1), "seed of the random samples, the point sampling and the retest noise");
  add_mm_per_unit_option(o);
  add_threads_option(o);
  add_device_option(o);
  po::variables_map vm;
  if (!parse_options("evaluate", "--model MODEL_DIR [--split test] [--generation] [--factors factors.csv]\n"
                     "       ledvae evaluate --samples DIR --reference DIR [--points N|all] [--reference-protocol]",
                     "The paper's evaluation of a trained model: reconstruction error (mean, median, max), diversity,\n"
                     "train-set diversity and specificity, with --generation the generation metrics, with --factors\n"
                     "how the codes carry the true factors. With --samples and --reference, the generation metrics of\n"
                     "any two folders of meshes in one template's correspondence.", o, args, vm))
    return 0;
  GenerationScoreOptions g;
  g.points = points_option(vm["points"].as<std::string>());
  g.reference_protocol = vm["reference-protocol"].as<bool>();
  g.seed = vm["seed"].as<std::uint64_t>();
  g.threads = threads_option(vm);
  if (vm.count("samples") || vm.count("reference")) return evaluate_folders(vm, g);
  if (!vm.count("model")) throw UsageError("evaluate needs --model (or --samples and --reference)");
  EvaluateOptions e;
  e.model_dir = vm["model"].as<std::string>();
  e.split = vm["split"].as<std::string>();
  e.factors = vm["factors"].as<std::string>();
  e.device = device_option(vm);
  if (vm.count("retest-noise-mm")) e.retest_noise_mm = vm["retest-noise-mm"].as<double>();
  e.mm_per_unit = mm_per_unit_option(vm);
  e.seed = g.seed;
  e.threads = g.threads;
  e.diversity_pairs = vm["diversity-pairs"].as<long long>();
  e.specificity_samples = vm["specificity-samples"].as<int>();
  e.generation = vm["generation"].as<bool>();
  e.generation_options = g;
  e.vp = vm["vp"].as<bool>();
  if (choice_option(vm, "vp-protocol", {"paper", "code"}) == "code") e.vp_options = VpOptions::code_protocol();
  e.vp_options.pairs = vm["vp-pairs"].as<int>();
  const EvaluateResult r = run_evaluate(e);
  const char* u = r.unit.c_str();
  std::printf("%s split, %zu meshes: reconstruction error mean %.5g %s (median %.5g, max %.5g); mean distance to the mean "
              "shape %.5g %s, ratio %.3f\n", r.split.c_str(), r.meshes, r.reconstruction_error, u, r.reconstruction_median,
              r.reconstruction_max, r.mean_distance_to_mean_shape, u, r.relative_error);
  if (r.diversity_pairs > 0)
    std::printf("diversity %.5g %s (%lld pairs of samples); train-set diversity %.5g %s\n", r.diversity, u, r.diversity_pairs,
                r.train_diversity, u);
  if (r.specificity_samples > 0) std::printf("specificity %.5g %s (%d samples)\n", r.specificity, u, r.specificity_samples);
  if (r.generation) print_generation(*r.generation);
  if (r.vp) {
    std::printf("variation predictability %.1f %% (chance %.1f %%; splits", 100 * r.vp->accuracy, 100 * r.vp->chance);
    for (double a : r.vp->split_accuracy) std::printf(" %.1f", 100 * a);
    std::printf("; %d pairs to train on, %d to test, %.0f s)\n", r.vp->train_pairs, r.vp->test_pairs, r.vp->seconds);
  }
  if (!e.factors.empty()) {
    std::printf("%-12s %10s %14s %14s\n", "region", "CCA(own)", "mean|r| own", "mean|r| other");
    for (const RegionFactorCarry& c : r.factors)
      std::printf("%-12s %10.3f %14.3f %14.3f\n", c.region.c_str(), c.cca_own, c.mean_abs_corr_own, c.mean_abs_corr_other);
    std::printf("%-12s %10.3f %14.3f %14.3f\n", "mean", r.mean_cca_own, r.mean_abs_corr_own, r.mean_abs_corr_other);
  }
  if (r.disentanglement) {
    const DisentanglementScores& d = *r.disentanglement;
    std::printf("MIG %.3f; DCI disentanglement %.3f, completeness %.3f, informativeness %.3f; on region blocks: "
                "disentanglement %.3f, completeness %.3f\n", d.mig, d.dci_disentanglement, d.dci_completeness,
                d.dci_informativeness, d.region_disentanglement, d.region_completeness);
  }
  if (r.retest_mean_sd)
    std::printf("test-retest with %.3g mm noise: codes move %.3f sd on average (max %.3f)\n", *e.retest_noise_mm,
                *r.retest_mean_sd, *r.retest_max_sd);
  write_json_option(vm, evaluation_json(r));
  return 0;
}

int edit_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "trained model directory")
      ("codes", po::value<std::string>()->default_value(""), "start from a subject's code in this codes CSV (ledvae encode)")
      ("subject", po::value<std::string>()->default_value(""), "the subject of --codes (default: its only row)")
      ("truncation", po::value<double>()->default_value(0.8, "0.8"), "standard deviation of the random codes (key r)")
      ("seed", po::value<std::uint64_t>()->default_value(1), "seed of the random codes")
      ("range", po::value<double>()->default_value(3.0), "the latent sliders span -range..range")
      ("save-to", po::value<std::string>()->default_value("."), "folder for saved meshes (key s) and screenshots (key p)")
      ("width", po::value<int>()->default_value(1100), "window width in pixels")
      ("height", po::value<int>()->default_value(800), "window height in pixels")
      ("drag-iterations", po::value<int>()->default_value(50), "Adam iterations of one drag (key d), as study manipulate")
      ("drag-lr", po::value<double>()->default_value(0.1), "Adam learning rate of one drag");
  add_mm_per_unit_option(o);
  add_threads_option(o, "LibTorch threads (0: all cores)");
  add_device_option(o);
  po::variables_map vm;
  if (!parse_options("edit", "--model MODEL_DIR [--codes codes.csv --subject ID]",
                     "An interactive window with the generated head: pick a region (slider, or keys n / b) and move its\n"
                     "kappa latents with the sliders. Keys: r random code, 0 back to the start, h heat map of the\n"
                     "distance from the starting shape (mm when the model knows its unit), s save the mesh as PLY,\n"
                     "p save a screenshot, q quit. Key d switches to direct manipulation: press on a vertex, drag\n"
                     "to where it should go, release; only the codes of the region owning the vertex are fitted\n"
                     "(Adam, --drag-iterations, --drag-lr) and the status line gives the distance before and\n"
                     "after. Starts from the zero code, or from a subject's code. Needs an X display.",
                     o, args, vm))
    return 0;
  EditOptions e;
  e.model_dir = vm["model"].as<std::string>();
  e.codes = vm["codes"].as<std::string>();
  e.subject = vm["subject"].as<std::string>();
  e.editor.width = vm["width"].as<int>();
  e.editor.height = vm["height"].as<int>();
  e.editor.truncation = vm["truncation"].as<double>();
  e.editor.slider_range = vm["range"].as<double>();
  e.editor.seed = vm["seed"].as<std::uint64_t>();
  e.editor.save_folder = vm["save-to"].as<std::string>();
  e.drag.iterations = vm["drag-iterations"].as<int>();
  e.drag.learning_rate = vm["drag-lr"].as<double>();
  e.mm_per_unit = mm_per_unit_option(vm);
  set_runtime_options(vm, e);
  run_edit(e);
  return 0;
}

}  // namespace ledvae
