// The subcommands: option parsing and printing only; the work is in the workflows they call.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "analysis/csv.h"
#include "analysis/errors.h"
#include "analysis/files.h"
#include "analysis/mesh_io.h"
#include "analysis/parallel.h"
#include "encoder/runtime.h"
#include "encoder/trainer.h"
#include "studies/bench.h"
#include "studies/encode.h"
#include "studies/cli.h"
#include "studies/edit.h"
#include "studies/model_commands.h"
#include "studies/options.h"
#include "studies/populations.h"
#include "studies/prepare.h"
#include "studies/report.h"
#include "studies/studies.h"
#include "studies/true_factors.h"
#include "studies/version.h"
#include "viz/display.h"
#include "viz/render.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {


void add_template_options(po::options_description& o) {
  o.add_options()
      ("template", po::value<std::string>()->required(), "segmented template mesh (PLY/OBJ/VTK/VTP) with RGBA region colours")
      ("palette", po::value<std::string>()->default_value(""), "region names: CSV name,red,green,blue (default: region_00, region_01, ...)")
      ("labels", po::value<std::string>()->default_value(""), "per-vertex regions instead of colours: CSV vertex,region")
      ("include-contours", po::bool_switch(), "add each colour's contour vertices to its region (needed for the FLAME template with K = 45)");
}

TemplateOptions template_options(const po::variables_map& vm) {
  TemplateOptions t;
  t.palette = vm["palette"].as<std::string>();
  t.labels = vm["labels"].as<std::string>();
  t.include_contours = vm["include-contours"].as<bool>();
  return t;
}

int phantom_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  o.add_options()
      ("out", po::value<std::string>()->required(), "output folder: phantom.ply (coloured template) and palette.csv")
      ("vertices", po::value<int>()->default_value(5000), "approximate vertex count (the phantom has 6 n^2 + 2)")
      ("force", po::bool_switch(), "replace a non-empty output folder");
  po::variables_map vm;
  if (!parse_options("phantom", "--out DIR [--vertices 5000]",
                     "Writes the built-in procedural head template with 12 named, coloured regions.", o, args, vm))
    return kExitOk;
  const int n = write_phantom(vm["out"].as<std::string>(), vm["vertices"].as<int>(), vm["force"].as<bool>());
  std::cout << "phantom with " << n << " vertices written to " << vm["out"].as<std::string>() << "\n";
  return kExitOk;
}

int synth_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  add_template_options(o);
  o.add_options()
      ("out", po::value<std::string>()->required(), "output folder: meshes/, factors.csv, subjects.csv, synth.json")
      ("subjects", po::value<int>()->default_value(100), "number of subjects")
      ("seed", po::value<std::uint64_t>()->default_value(1), "random seed (same seed, same meshes)")
      ("factors-per-region", po::value<int>()->default_value(5), "true shape factors per region (below kappa, the codes of a region are rank-deficient)")
      ("amplitude", po::value<double>()->default_value(0.02), "peak displacement of one factor, as a fraction of the bounding-box diagonal")
      ("size-std", po::value<double>()->default_value(0.03, "0.03"), "relative std of the global size factor (0: none)")
      ("fade-hops", po::value<int>()->default_value(3), "edges over which each field fades to zero at its region border")
      ("shift", po::value<std::vector<std::string>>()->multitoken(), "region:k:delta — add delta to factor k (1-based) of that region for the cases; repeatable")
      ("shift-fraction", po::value<double>()->default_value(0.5), "share of subjects that are cases when --shift is given")
      ("age-effect", po::value<std::vector<std::string>>()->multitoken(), "region:k:delta — add delta per 10 years of age to factor k of that region; repeatable")
      ("age-case-shift", po::value<double>()->default_value(0.0), "cases are older by this many 10-year units (a confounder with --age-effect)")
      ("threads", po::value<int>()->default_value(0), "worker threads (0: all cores)")
      ("force", po::bool_switch(), "replace a non-empty output folder");
  po::variables_map vm;
  if (!parse_options("synth", "--template T.ply [--palette P.csv] --out DIR --subjects N --seed S [...]",
                     "Writes a Gaussian shape population with known per-region factors (ground truth for\n"
                     "disentanglement) and optional group shifts (a cohort with a known local difference).",
                     o, args, vm))
    return kExitOk;
  const Template t = load_template(vm["template"].as<std::string>(), template_options(vm));
  SynthOptions s;
  s.subjects = vm["subjects"].as<int>();
  s.seed = vm["seed"].as<std::uint64_t>();
  s.factors_per_region = vm["factors-per-region"].as<int>();
  s.amplitude = vm["amplitude"].as<double>();
  s.size_std = vm["size-std"].as<double>();
  s.fade_hops = vm["fade-hops"].as<int>();
  s.shift_fraction = vm["shift-fraction"].as<double>();
  if (s.fade_hops < 1) throw UsageError("--fade-hops must be at least 1");
  if (!(s.shift_fraction > 0 && s.shift_fraction < 1)) throw UsageError("--shift-fraction must be in (0, 1)");
  if (vm.count("shift"))
    for (const auto& text : vm["shift"].as<std::vector<std::string>>())
      s.shifts.push_back(parse_factor_shift(text, t, s.factors_per_region));
  if (vm.count("age-effect"))
    for (const auto& text : vm["age-effect"].as<std::vector<std::string>>())
      s.age_effects.push_back(parse_factor_shift(text, t, s.factors_per_region, "age-effect"));
  s.age_case_shift = vm["age-case-shift"].as<double>();
  write_synthetic_population(t, s, vm["out"].as<std::string>(), vm["force"].as<bool>(), threads_option(vm));
  std::cout << s.subjects << " subjects with " << t.region_count() * s.factors_per_region + 1
            << " true factors written to " << vm["out"].as<std::string>() << "\n";
  return kExitOk;
}

int sample_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  o.add_options()
      ("pca-model", po::value<std::string>()->required(), "folder with mean.ply, components.npy (C x 3N) and variances.npy (C)")
      ("out", po::value<std::string>()->required(), "output folder for sample_00000.ply, ...")
      ("subjects", po::value<int>()->default_value(100), "number of samples")
      ("seed", po::value<std::uint64_t>()->default_value(1), "random seed")
      ("std-scale", po::value<double>()->default_value(1.0), "scale s of the standard deviations")
      ("threads", po::value<int>()->default_value(0), "worker threads (0: all cores)")
      ("force", po::bool_switch(), "replace a non-empty output folder");
  po::variables_map vm;
  if (!parse_options("sample", "--pca-model DIR --out DIR --subjects N --seed S [--std-scale s]",
                     "Samples a PCA shape model: x = mean + sum_c eps_c sqrt(lambda_c) s component_c.", o, args, vm))
    return kExitOk;
  write_pca_samples(vm["pca-model"].as<std::string>(), vm["out"].as<std::string>(), vm["subjects"].as<int>(),
                    vm["seed"].as<std::uint64_t>(), vm["std-scale"].as<double>(), vm["force"].as<bool>(),
                    threads_option(vm));
  std::cout << vm["subjects"].as<int>() << " samples written to " << vm["out"].as<std::string>() << "\n";
  return kExitOk;
}

void add_prepare_options(po::options_description& o) {
  o.add_options()
      ("kappa", po::value<int>()->default_value(5), "latent variables per region (selected eigenvectors)")
      ("eigen-k", po::value<int>()->default_value(50), "eigenvectors computed per region (K; clamped to N_region - 1)")
      ("split", po::value<std::string>()->default_value("89/5/6"), "train/val/test percentages (by sorted index mod 100)")
      ("first-kappa", po::bool_switch(), "ablation: take the first kappa eigenvectors instead of the max-variance ones")
      ("no-standardise", po::bool_switch(), "ablation: do not standardise the eigenprojections (m* = 0, s* = 1)")
      ("remove-first", po::value<int>()->default_value(0), "drop this many lowest eigenvectors before selection")
      ("sampling", po::value<std::string>()->default_value("4,4,4,4"), "pooling factor of each hierarchy level (quadric edge collapse)")
      ("spiral-length", po::value<int>()->default_value(9), "spiral length L (vertices per spiral)")
      ("dilation", po::value<int>()->default_value(1), "spiral dilation d (every d-th of the first L*d)")
      ("threads", po::value<int>()->default_value(0), "worker threads (0: all cores)");
}

std::vector<int> parse_sampling(const std::string& text) {
  std::vector<int> factors;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      size_t used = 0;
      const int f = std::stoi(item, &used);
      if (used != item.size() || f < 1) throw std::invalid_argument(item);
      factors.push_back(f);
    } catch (const std::exception&) {
      throw UsageError("--sampling '" + text + "': expected comma-separated integers >= 1, e.g. 4,4,4,4");
    }
  }
  if (factors.empty()) throw UsageError("--sampling needs at least one level");
  return factors;
}

PrepareOptions prepare_options(const po::variables_map& vm) {
  PrepareOptions p;
  p.eigen_k = vm["eigen-k"].as<int>();
  p.selection.kappa = vm["kappa"].as<int>();
  p.selection.max_variance = !vm["first-kappa"].as<bool>();
  p.selection.standardise = !vm["no-standardise"].as<bool>();
  p.selection.remove_first = vm["remove-first"].as<int>();
  p.split = parse_split(vm["split"].as<std::string>());
  p.threads = threads_option(vm);
  if (p.eigen_k < 1) throw UsageError("--eigen-k must be at least 1");
  if (p.selection.kappa < 1) throw UsageError("--kappa must be at least 1");
  if (p.selection.remove_first < 0) throw UsageError("--remove-first must be non-negative");
  p.sampling = parse_sampling(vm["sampling"].as<std::string>());
  p.spiral_length = vm["spiral-length"].as<int>();
  p.dilation = vm["dilation"].as<int>();
  if (p.spiral_length < 1 || p.dilation < 1) throw UsageError("--spiral-length and --dilation must be at least 1");
  return p;
}

int prepare_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  add_template_options(o);
  o.add_options()
      ("data", po::value<std::string>(), "folder of meshes in template correspondence (recursive)")
      ("subjects", po::value<std::string>(), "or a subjects CSV with columns subject,file[,...]")
      ("out", po::value<std::string>()->required(), "model directory to write")
      ("force", po::bool_switch(), "replace a model directory prepared from another template or parameters");
  add_prepare_options(o);
  po::variables_map vm;
  if (!parse_options("prepare", "--template T.ply [--palette P.csv] (--data DIR | --subjects CSV) --out MODEL_DIR [...]",
                     "Computes the local eigenbases of every region, the split, the normalisation and the\n"
                     "coordinate cache, and writes the model directory.", o, args, vm))
    return kExitOk;
  if (vm.count("data") == vm.count("subjects")) throw UsageError("give exactly one of --data and --subjects");
  PrepareOptions p = prepare_options(vm);
  p.template_file = vm["template"].as<std::string>();
  p.template_options = template_options(vm);
  if (vm.count("data")) p.data_folder = vm["data"].as<std::string>();
  else p.subjects_csv = vm["subjects"].as<std::string>();
  p.out = vm["out"].as<std::string>();
  p.force = vm["force"].as<bool>();
  p.command_line = command_line;
  const PrepareReport report = prepare_model(p);
  std::cout << format_prepare_summary(report) << "model directory: " << p.out.string() << "\n";
  return kExitOk;
}


int demo_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  o.add_options()
      ("out", po::value<std::string>()->default_value("ledvae-demo"), "folder for everything the demo writes (replaced on each run)")
      ("subjects", po::value<int>()->default_value(400), "synthetic subjects of the training population")
      ("cohort", po::value<int>()->default_value(160), "subjects of the two-group cohort (half of them cases)")
      ("vertices", po::value<int>()->default_value(5000), "phantom vertex count")
      ("seed", po::value<std::uint64_t>()->default_value(1), "random seed")
      ("epochs", po::value<int>()->default_value(10), "LED-VAE training epochs")
      ("permutations", po::value<long>()->default_value(999), "label permutations of the group comparison")
      ("threads", po::value<int>()->default_value(0), "worker threads (0: all cores)");
  po::variables_map vm;
  if (!parse_options("demo", "[--out ledvae-demo] [--subjects 400] [--cohort 160] [--epochs 10]",
                     "Runs the chain on the built-in phantom with no input: phantom -> synthetic training population ->\n"
                     "prepare -> a short LED-VAE training -> a two-group cohort with a known difference in the nose ->\n"
                     "encode -> eigenprojection study -> latent traversals -> group comparison with effect maps -> one\n"
                     "subject's profile -> report.html (figures need an X display: xvfb-run -a ledvae demo).",
                     o, args, vm))
    return kExitOk;
  const auto start = std::chrono::steady_clock::now();
  const fs::path out = vm["out"].as<std::string>();
  if (fs::exists(out) && !fs::is_empty(out) && !fs::exists(out / ".ledvae-demo"))
    throw InputError(out.string() + ": exists and was not written by `ledvae demo`; choose another --out");
  fs::create_directories(out);
  write_file_atomically(out / ".ledvae-demo", [](std::ostream& f) { f << "written by ledvae demo\n"; });
  const int threads = threads_option(vm);
  const std::uint64_t seed = vm["seed"].as<std::uint64_t>();
  const std::string thread_text = std::to_string(threads);
  std::cout << "[1/9] phantom template\n";
  const int n = write_phantom(out / "phantom", vm["vertices"].as<int>(), true);
  std::cout << "      " << n << " vertices, 12 regions: " << (out / "phantom" / "phantom.ply").string() << "\n";
  TemplateOptions to;
  to.palette = out / "phantom" / "palette.csv";
  const Template t = load_template(out / "phantom" / "phantom.ply", to);
  SynthOptions s;
  s.subjects = vm["subjects"].as<int>();
  s.seed = seed;
  std::cout << "[2/9] synthetic training population: " << s.subjects << " subjects, " << s.factors_per_region
            << " true factors per region\n";
  write_synthetic_population(t, s, out / "population", true, threads);
  SynthOptions cohort = s;
  cohort.subjects = vm["cohort"].as<int>();
  cohort.seed = seed + 1000;
  cohort.shifts.push_back(parse_factor_shift("nose:1:1.5", t, s.factors_per_region));
  write_synthetic_population(t, cohort, out / "cohort", true, threads);
  SynthOptions patient = s;
  patient.subjects = 1;
  patient.seed = seed + 2000;
  patient.shifts.push_back(parse_factor_shift("nose:1:4", t, s.factors_per_region));
  write_synthetic_population(t, patient, out / "patient", true, threads);
  std::cout << "      and a cohort of " << cohort.subjects << " (cases: nose factor 1 shifted by +1.5 sd), and one patient (nose factor 1 at +4 sd)\n";
  std::cout << "[3/9] prepare\n";
  PrepareOptions p;
  p.template_file = out / "phantom" / "phantom.ply";
  p.template_options = to;
  p.subjects_csv = out / "population" / "subjects.csv";
  p.out = out / "model";
  p.eigen_k = 30;  // the phantom's smallest regions have about 40 vertices
  p.force = true;
  p.threads = threads;
  p.command_line = command_line;
  const PrepareReport report = prepare_model(p);
  std::cout << format_prepare_summary(report);
  std::cout << "[4/9] train a short LED-VAE (" << vm["epochs"].as<int>() << " epochs, batch 8, Adam 1e-3, alpha 1)\n";
  TrainOptions train;
  train.epochs = vm["epochs"].as<int>();
  // A few minutes of CPU: smaller batches, a larger step and lighter smoothing than the 40-epoch
  // defaults, so that the short run visibly learns.
  train.batch_size = 8;
  train.lr = 1e-3;
  train.alpha = 1.0;
  train.seed = seed;
  train.threads = threads;
  train.command_line = command_line;
  const TrainReport trained = train_model(p.out, train);
  std::printf("      %d iterations per epoch, %.1fs; last epoch: train loss %.4f, reconstruction %.4f\n",
              trained.iterations_per_epoch, trained.seconds, trained.epochs.back().train_total,
              trained.epochs.back().train_reconstruction);
  std::cout << "[5/9] encode the cohort\n";
  EncodeOptions e;
  e.model_dir = p.out;
  e.scans = read_subjects_csv(out / "cohort" / "subjects.csv");
  e.out = out / "cohort_codes.csv";
  e.threads = threads;
  const EncodeReport encoded = encode_scans(e);
  std::printf("      %d subjects encoded into %s (%d latents each)\n", encoded.encoded, e.out.string().c_str(),
              report.regions.empty() ? 0 : static_cast<int>(report.regions.size()) * p.selection.kappa);
  const fs::path results = out / "results";
  const std::string model = p.out.string();
  std::cout << "[6/9] eigenprojection study (training split)\n      ";
  std::cout.flush();
  eigenprojection_study({"--model", model, "--out", (results / "eigenprojections").string(), "--force", "--threads", thread_text}, command_line);
  std::cout << "[7/9] latent traversals: how much of each latent's displacement stays in its own region\n";
  std::vector<std::string> traversal_args = {"--model", model, "--out", (results / "traversals").string(), "--force", "--threads", thread_text};
  const size_t true_factors = t.regions().size() * static_cast<size_t>(s.factors_per_region) + 1;
  if (model_split(p.out, "train").names.size() > 2 * true_factors) {  // enough meshes to fit the factors' displacement fields
    traversal_args.push_back("--factors");
    traversal_args.push_back((out / "population" / "factors.csv").string());
  }
  traversal_study(traversal_args, command_line);
  std::cout << "[8/9] compare cases with controls, region by region (known difference: nose)\n";
  compare_study({"--codes", e.out.string(), "--subjects", (out / "cohort" / "subjects.csv").string(), "--group", "group",
                 "--reference", "control", "--permutations", std::to_string(vm["permutations"].as<long>()), "--model", model,
                 "--out", (results / "compare").string(), "--force", "--threads", thread_text},
                command_line);
  std::cout << "[9/9] normative profile of the patient against the cohort's controls\n";
  profile_study({"--model", model, "--reference", e.out.string(), "--reference-subjects", (out / "cohort" / "subjects.csv").string(),
                 "--match", "group=control", "--scan", (out / "patient" / "meshes" / "subject_00000.ply").string(), "--subject",
                 "patient", "--out", (results / "profile").string(), "--force", "--threads", thread_text},
                command_line);
  write_report({results / "compare", results / "profile", results / "traversals", results / "eigenprojections"}, out / "report.html", "ledvae demo", 60);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("demo finished in %.1fs; model directory: %s; results: %s; report: %s\n", seconds, p.out.string().c_str(),
              results.string().c_str(), (out / "report.html").string().c_str());
  return kExitOk;
}

int render_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  o.add_options()
      ("mesh", po::value<std::string>()->required(), "mesh to render (its vertex colours are used when present)")
      ("faces-from", po::value<std::string>()->default_value(""), "take the faces (and colours) from this template, for vertex-only meshes")
      ("out", po::value<std::string>()->required(), "PNG file to write")
      ("width", po::value<int>()->default_value(800), "image width in pixels")
      ("height", po::value<int>()->default_value(800), "image height in pixels")
      ("camera", po::value<std::string>()->default_value("three-quarter"), "front, left, right or three-quarter")
      ("field", po::value<std::string>(), "FILE.csv:COLUMN — colour by a per-vertex field (one row per vertex, e.g. a study's effect_*.csv)")
      ("colour-map", po::value<std::string>()->default_value("diverging"), "sequential (0..max, distances) or diverging (-max..max, signed)")
      ("max", po::value<double>()->default_value(0), "end of the colour scale (0: the field's largest magnitude)")
      ("title", po::value<std::string>()->default_value(""), "scalar bar title with units (default: the column name)");
  po::variables_map vm;
  if (!parse_options("render", "--mesh FILE --out FILE.png [--camera three-quarter] [--field effect.csv:displacement]",
                     "Renders a mesh offscreen with its region colours, or a per-vertex field through a colour map with a\n"
                     "scalar bar (needs an X display: xvfb-run -a).", o, args, vm))
    return kExitOk;
  RenderOptions r;
  r.width = vm["width"].as<int>();
  r.height = vm["height"].as<int>();
  if (r.width < 16 || r.height < 16 || r.width > 8192 || r.height > 8192)
    throw UsageError("--width and --height must be between 16 and 8192");
  r.camera = parse_camera_preset(vm["camera"].as<std::string>());
  Mesh mesh = read_mesh(vm["mesh"].as<std::string>());
  if (!vm["faces-from"].as<std::string>().empty()) {
    const Mesh t = read_mesh(vm["faces-from"].as<std::string>());
    if (t.vertex_count() != mesh.vertex_count())
      throw InputError(vm["mesh"].as<std::string>() + ": has " + std::to_string(mesh.vertex_count()) +
                       " vertices, the template has " + std::to_string(t.vertex_count()));
    mesh.F = t.F;
    if (!mesh.has_colours()) mesh.C = t.C;
  }
  if (mesh.face_count() == 0) throw InputError(vm["mesh"].as<std::string>() + ": has no faces (give --faces-from TEMPLATE)");
  if (vm.count("field")) {
    const std::string spec = vm["field"].as<std::string>();
    const size_t colon = spec.rfind(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == spec.size())
      throw UsageError("--field '" + spec + "': expected FILE.csv:COLUMN");
    const CsvTable table = read_csv(spec.substr(0, colon));
    const int column = table.column(spec.substr(colon + 1));
    if (static_cast<int>(table.rows.size()) != mesh.vertex_count())
      throw InputError(table.file + ": " + std::to_string(table.rows.size()) + " rows for a mesh of " + std::to_string(mesh.vertex_count()) +
                       " vertices (one row per vertex expected)");
    ScalarField field;
    field.values.resize(mesh.vertex_count());
    for (size_t i = 0; i < table.rows.size(); ++i) {
      const std::string& cell = table.rows[i][static_cast<size_t>(column)];
      field.values[static_cast<Eigen::Index>(i)] = cell == "NA" ? std::nan("") : table.number(i, column);
    }
    field.map = parse_colour_map(vm["colour-map"].as<std::string>());
    field.max = vm["max"].as<double>();
    field.title = vm["title"].as<std::string>().empty() ? spec.substr(colon + 1) : vm["title"].as<std::string>();
    r.field = field;
  }
  render_mesh_png(mesh, vm["out"].as<std::string>(), r);
  std::cout << "rendered " << vm["out"].as<std::string>() << "\n";
  return kExitOk;
}

int info_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  o.add_options()("threads", po::value<int>()->default_value(0), "LibTorch intra-op threads (0: all cores)")
      ("device", po::value<std::string>()->default_value("cpu"), "cpu or cuda");
  po::variables_map vm;
  if (!parse_options("info", "[--threads N] [--device cpu]", "Prints the program version and its numeric back ends.", o,
                     args, vm))
    return kExitOk;
  configure_torch({vm["device"].as<std::string>(), threads_option(vm)});
  std::cout << "ledvae " << kLedvaeVersion << "\n" << torch_summary() << "\n";
  return kExitOk;
}

}  // namespace

const std::vector<Subcommand>& subcommands() {
  static const std::vector<Subcommand> list = {
      {"demo", "run the whole chain on the built-in phantom (no input needed)", demo_command},
      {"phantom", "write the built-in procedural head template", phantom_command},
      {"synth", "synthetic population with known per-region factors on a template", synth_command},
      {"sample", "sample a PCA shape model", sample_command},
      {"prepare", "template + meshes -> model directory (local eigenbases, split, normalisation)", prepare_command},
      {"train", "train the LED-VAE (or plain VAE) of a prepared model directory", train_command},
      {"encode", "scans -> per-region codes CSV through a trained model", encode_command},
      {"generate", "meshes from random codes, a codes CSV or a latent traversal", generate_command},
      {"evaluate", "reconstruction error on a split; with factors.csv, how the codes carry the true factors", evaluate_command},
      {"render", "render a mesh with its region colours to PNG", render_command},
      {"edit", "interactive latent editor: a region's sliders move its part of the generated head", edit_command},
      {"info", "version, LibTorch threads, CUDA and BLAS speed", info_command},
      {"study", "statistical studies: eigenprojections, normality, compare, associate, profile, traversals", study_command},
      {"report", "one self-contained HTML page from study results folders", report_command},
      {"bench", "benchmark the eigendecomposition and prepare on a template", bench_command},
  };
  return list;
}

}  // namespace ledvae
