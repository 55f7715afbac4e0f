// The commands that make and look at data: phantom, synth, sample, prepare, render, info.
#include <cmath>
#include <cstdio>
#include <iostream>

#include "analysis/io/csv.h"
#include "analysis/core/errors.h"
#include "analysis/io/mesh_io.h"
#include "encoder/runtime.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "cli/registry.h"
#include "workflows/pca_transfer.h"
#include "workflows/populations.h"
#include "workflows/prepare.h"
#include "analysis/core/version.h"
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

}  // namespace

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
      ("region-amplitude", po::value<std::vector<std::string>>()->multitoken(), "region=factor — multiply that region's amplitude "
       "(e.g. eyes=0.2: FLAME's eyeballs at the face's amplitude vary in radius by about 9 mm, real ones by about 1); repeatable")
      ("size-std", po::value<double>()->default_value(0.03, "0.03"), "relative std of the global size factor (0: none)")
      ("fade-hops", po::value<int>()->default_value(3), "edges over which each field fades to zero at its region border")
      ("smooth", po::value<int>()->default_value(0), "iterations of neighbour averaging of each factor's field inside its region (0: none); "
       "on FLAME at amplitude 0.02, 20 iterations halve the faces that fold (about 1,850 -> 710-910 of 9,976; README)")
      ("tangential", po::value<double>()->default_value(0.0), "each factor also moves its region tangentially, with a "
       "pattern of its own, this many times its normal peak (0: along the normals only; real faces: about 2)")
      ("region-correlation", po::value<double>()->default_value(0.0), "correlation in [0, 1) between factor k of any two "
       "regions (a shared part per factor index; real faces are correlated across regions, 0: independent)")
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
  if (vm.count("region-amplitude"))
    for (const auto& text : vm["region-amplitude"].as<std::vector<std::string>>()) s.region_amplitudes.push_back(parse_region_amplitude(text, t));
  s.fade_hops = vm["fade-hops"].as<int>();
  s.smooth_iterations = vm["smooth"].as<int>();
  s.tangential = vm["tangential"].as<double>();
  s.region_correlation = vm["region-correlation"].as<double>();
  s.shift_fraction = vm["shift-fraction"].as<double>();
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

int transfer_pca_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  o.add_options()
      ("pca-model", po::value<std::string>()->required(), "the source model's folder: mean.ply (any topology; triangles), "
       "components.npy (C x 3N, interleaved xyz) and variances.npy (C)")
      ("template", po::value<std::string>()->required(), "the template whose topology the model is carried into (e.g. the "
       "segmented head of `prepare --template`)")
      ("out", po::value<std::string>()->required(), "output PCA model folder (mean.ply, components.npy, variances.npy) for `ledvae sample`, and support.csv "
       "(per template vertex: distance to the source's surface in mm, supported 0/1; unsupported vertices take the "
       "displacements of the nearest source point)")
      ("mm-per-unit", po::value<double>()->required(), "millimetres per template unit (4000 for the released FLAME-topology head)")
      ("source-mm-per-unit", po::value<double>()->required(), "millimetres per unit of the source model (10 for a model in centimetres)")
      ("scale", po::value<std::string>()->default_value("keep"), "keep: the source's size is anatomy (rigid pose); fit: a "
       "similarity pose that also removes a scale")
      ("noise-mm", po::value<double>()->default_value(0.5), "the floor of the registration's match cut-offs (mm)")
      ("max-distance-mm", po::value<double>()->default_value(30.0), "matches within this distance are trusted whatever the median distance")
      ("stiffness", po::value<std::string>()->default_value("50,20,10,5,2"), "non-rigid ICP stiffness schedule (decreasing; normalised frame)")
      ("source-landmarks", po::value<std::string>(), "CSV name,vertex (0-based) of landmarks on the source model's mean; with "
       "--template-landmarks the pose starts from them and non-rigid ICP pulls the template's landmark vertices onto the "
       "source's (without them the correspondence between landmarks is wherever closest points slide to)")
      ("template-landmarks", po::value<std::string>(), "CSV name,vertex of the template's landmarks (the same names)")
      ("landmark-weight", po::value<double>()->default_value(NicpOptions().landmark_weight), "weight of a landmark against one "
       "vertex's surface match in non-rigid ICP");
  add_threads_option(o, "threads for closest points (0: all cores)");
  add_force_option(o);
  po::variables_map vm;
  if (!parse_options("transfer-pca", "--pca-model DIR --template MESH --out DIR --mm-per-unit X --source-mm-per-unit Y",
                     "Carries a PCA shape model of another topology (a public morphable model) into the template's topology:\n"
                     "its mean is registered like a raw scan (pose, then non-rigid ICP of the template onto it) and each\n"
                     "component is read off the posed source at the closest surface point of every registered template\n"
                     "vertex. The output is in the template's frame and units; `ledvae sample` draws populations from it.",
                     o, args, vm))
    return kExitOk;
  const double mm = vm["mm-per-unit"].as<double>(), source_mm = vm["source-mm-per-unit"].as<double>();
  if (!(mm > 0) || !(source_mm > 0)) throw UsageError("--mm-per-unit and --source-mm-per-unit must be positive");
  PcaTransferOptions t;
  t.source_scale = source_mm / mm;
  t.registration.fit_scale = choice_option(vm, "scale", {"keep", "fit"}) == "fit";
  t.registration.noise = vm["noise-mm"].as<double>() / mm;
  t.registration.max_distance = vm["max-distance-mm"].as<double>() / mm;
  t.registration.nicp.stiffness = parse_double_list(vm["stiffness"].as<std::string>(), "--stiffness");
  t.registration.threads = threads_option(vm);
  t.registration.nicp.landmark_weight = vm["landmark-weight"].as<double>();
  if (!(t.registration.nicp.landmark_weight >= 0)) throw UsageError("--landmark-weight must not be negative");
  if (vm.count("source-landmarks") != vm.count("template-landmarks")) throw UsageError("--source-landmarks and --template-landmarks go together");
  const PcaModel source = load_pca_model(vm["pca-model"].as<std::string>());
  const Mesh template_mesh = read_mesh(vm["template"].as<std::string>());
  if (vm.count("source-landmarks")) {
    const std::string source_file = vm["source-landmarks"].as<std::string>(), template_file = vm["template-landmarks"].as<std::string>();
    const TemplateLandmarks on_source = read_template_landmarks(source_file, source.mean.vertex_count());
    const TemplateLandmarks on_template = read_template_landmarks(template_file, template_mesh.vertex_count());
    try {
      t.landmarks = pair_model_landmarks(source.mean, on_source, on_template);
    } catch (const InputError& e) {
      throw InputError(source_file + " / " + template_file + ": " + e.what());
    }
  }
  const PcaTransfer result = transfer_pca_model(source, template_mesh, t);
  write_pca_transfer(vm["out"].as<std::string>(), result, mm, vm["force"].as<bool>());
  const Registration& r = result.registration;
  std::printf("%lld components carried from %d to %d vertices into %s: template supported %.1f %%, distance to the source "
              "mean median %.3f mm, p95 %.3f mm, pose scale %.4f\n",
              static_cast<long long>(result.model.components.rows()), source.mean.vertex_count(), template_mesh.vertex_count(),
              vm["out"].as<std::string>().c_str(), 100 * r.support_share, r.distance_median * mm, r.distance_p95 * mm, r.pose.scale);
  return kExitOk;
}

namespace {

void add_prepare_options(po::options_description& o) {
  o.add_options()
      ("kappa", po::value<int>()->default_value(5), "latent variables per region (selected eigenvectors)")
      ("eigen-k", po::value<int>()->default_value(50), "eigenvectors computed per region (K; clamped to N_region - 1)")
      ("signed-distance", po::value<std::string>()->default_value(signed_distance_name(PrepareOptions().signed_distance)),
       "field whose local eigenprojections are the targets: norm (the paper's sign(<d,n>)|d|), normal (<d,n>) or xyz "
       "(the three coordinates of d, kappa chosen per region across them by variance); see the README")
      ("std-floor", po::value<double>()->default_value(0.25), "floor of the per-coordinate std that standardises the "
       "network input, as a fraction of its median (0: the reference's plain per-vertex std); keeps scanner noise on "
       "near-static vertices from dominating the encoder")
      ("mm-per-unit", po::value<double>(), "millimetres per template unit, recorded in model.json; studies and `register` "
       "that speak in mm need it (1 for millimetres; the released FLAME-topology head is 0.038 units wide, so 4000 "
       "makes it an adult's 152 mm; README, *What prepare computes*)")
      ("split", po::value<std::string>()->default_value("89/5/6"), "train/val/test percentages (by sorted index mod 100)")
      ("first-kappa", po::bool_switch(), "ablation: take the first kappa eigenvectors instead of the max-variance ones")
      ("no-standardise", po::bool_switch(), "ablation: do not standardise the eigenprojections (m* = 0, s* = 1)")
      ("remove-first", po::value<int>()->default_value(0), "drop this many lowest eigenvectors before selection")
      ("sampling", po::value<std::string>()->default_value("4,4,4,4"), "pooling factor of each hierarchy level (quadric edge collapse)")
      ("spiral-length", po::value<int>()->default_value(9), "spiral length L (vertices per spiral)")
      ("dilation", po::value<int>()->default_value(1), "spiral dilation d (every d-th of the first L*d)")
      ("align-training", po::value<std::string>()->default_value("none"),
       "none: the meshes' own frame is the model's frame (right when they already share one, e.g. the outputs of "
       "`ledvae register`); procrustes: a generalised Procrustes (rigid) alignment of the training meshes first, every "
       "mesh aligned to their mean, and later every scan that `encode`, `register` or `study profile` reads is aligned "
       "to it the same way (so a scan's pose never moves its codes; for training meshes in their cameras' poses: 6x "
       "smaller reconstruction error, README)")
      ("threads", po::value<int>()->default_value(0), "worker threads (0: all cores)");
}

PrepareOptions prepare_options(const po::variables_map& vm) {
  PrepareOptions p;
  p.eigen_k = vm["eigen-k"].as<int>();
  p.selection.kappa = vm["kappa"].as<int>();
  p.selection.max_variance = !vm["first-kappa"].as<bool>();
  p.selection.standardise = !vm["no-standardise"].as<bool>();
  p.selection.remove_first = vm["remove-first"].as<int>();
  p.signed_distance = parse_signed_distance(vm["signed-distance"].as<std::string>());
  p.std_floor_fraction = vm["std-floor"].as<double>();
  if (vm.count("mm-per-unit")) p.mm_per_unit = vm["mm-per-unit"].as<double>();
  p.split = parse_split(vm["split"].as<std::string>());
  p.threads = threads_option(vm);
  p.sampling = parse_int_list(vm["sampling"].as<std::string>(), "--sampling", 1);
  p.spiral_length = vm["spiral-length"].as<int>();
  p.dilation = vm["dilation"].as<int>();
  p.align_training = choice_option(vm, "align-training", {"none", "procrustes"}) == "procrustes";
  return p;
}

}  // namespace

int prepare_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  add_template_options(o);
  o.add_options()
      ("data", po::value<std::string>(), "folder of meshes in template correspondence (recursive)")
      ("subjects", po::value<std::string>(), "or a subjects CSV with columns subject,file[,...]")
      ("out", po::value<std::string>()->required(), "model directory to write")
      ("template-landmarks", po::value<std::string>(), "CSV name,vertex (0-based template vertices) of named landmarks, kept in "
       "the model: `register --landmarks` then starts each scan's pose from its own landmarks of these names")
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
  if (vm.count("template-landmarks")) p.template_landmarks = vm["template-landmarks"].as<std::string>();
  p.force = vm["force"].as<bool>();
  p.command_line = command_line;
  const PrepareReport report = prepare_model(p);
  std::cout << format_prepare_summary(report) << "model directory: " << p.out.string() << "\n";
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
      ("title", po::value<std::string>()->default_value(""), "scalar bar title with units (default: the column name)")
      ("overlay", po::value<std::string>(), "a second mesh in the same frame drawn over the first as red edges (e.g. register's "
       "<subject>.ply over its <subject>_scan.ply)");
  po::variables_map vm;
  if (!parse_options("render", "--mesh FILE --out FILE.png [--camera three-quarter] [--field effect.csv:displacement]",
                     "Renders a mesh offscreen with its region colours, or a per-vertex field through a colour map with a\n"
                     "scalar bar (needs an X display: xvfb-run -a).", o, args, vm))
    return kExitOk;
  RenderOptions r;
  r.width = vm["width"].as<int>();
  r.height = vm["height"].as<int>();
  check_render_size(r);
  r.camera = parse_camera_preset(vm["camera"].as<std::string>());
  const Mesh mesh = read_mesh_with_faces_from(vm["mesh"].as<std::string>(), vm["faces-from"].as<std::string>());
  if (vm.count("field")) {
    r.field = read_vertex_field(vm["field"].as<std::string>(), mesh.vertex_count());
    r.field->map = parse_colour_map(vm["colour-map"].as<std::string>());
    r.field->max = vm["max"].as<double>();
    if (!vm["title"].as<std::string>().empty()) r.field->title = vm["title"].as<std::string>();
  }
  if (vm.count("overlay")) r.wireframe = read_mesh(vm["overlay"].as<std::string>());
  render_mesh_png(mesh, vm["out"].as<std::string>(), r);
  std::cout << "rendered " << vm["out"].as<std::string>() << "\n";
  return kExitOk;
}

int info_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  add_threads_option(o, "LibTorch intra-op threads (0: all cores)");
  add_device_option(o);
  po::variables_map vm;
  if (!parse_options("info", "[--threads N] [--device cpu]", "Prints the program version and its numeric back ends.", o,
                     args, vm))
    return kExitOk;
  configure_torch({device_option(vm), threads_option(vm)});
  std::cout << "ledvae " << kLedvaeVersion << "\n" << torch_summary() << "\n";
  return kExitOk;
}


}  // namespace ledvae
