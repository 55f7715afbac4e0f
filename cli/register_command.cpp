// register (raw scans -> template correspondence) and simulate-scan (a mesh in correspondence made to
// look like a camera's raw scan, with the truth kept, for tests and benchmarks).
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/io/landmarks.h"
#include "analysis/io/mesh_io.h"
#include "analysis/synthetic/raw_scan.h"
#include "cli/command_options.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "workflows/encode.h"
#include "workflows/register.h"

namespace ledvae {

void add_study_scan_unit_option(po::options_description& o) {
  o.add_options()("scan-mm-per-unit", po::value<double>(), "with --register: the raw scans' unit in mm (1: a camera's scans in mm; 10: cm; "
                  "1000: m) for a model that records its unit (default: the scans are in the model's unit already)");
}

void apply_study_scan_unit_option(const po::variables_map& vm, std::optional<RegisterOptions>& registration) {
  if (!vm.count("scan-mm-per-unit")) return;
  if (!registration) throw UsageError("--scan-mm-per-unit is the unit of a raw scan: it needs --register");
  registration->scan_mm_per_unit = vm["scan-mm-per-unit"].as<double>();
}

po::options_description register_option_table() {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "model directory; trained for the prior fit (prepared suffices for --fit nicp)")
      ("scans", po::value<std::string>(), "folder of raw scans (ply, obj, stl, vtk, vtp; recursive)")
      ("subjects", po::value<std::string>(), "or a subjects CSV subject,file,...")
      ("files", po::value<std::vector<std::string>>()->multitoken(), "or scan files (also accepted as plain arguments)")
      ("out", po::value<std::string>()->required(), "output folder: <subject>.ply, <subject>_fit.ply, registration.csv")
      ("fit", po::value<std::string>()->default_value("prior+normal"),
       "prior+nicp: the trained generator's code and pose, then a free-form non-rigid ICP from it; prior+normal: the "
       "generator, then each vertex moved along its normal onto the scan (a smooth field; the correspondence along the "
       "surface stays the prior's); prior: the generator only (every output a shape the model can make); nicp: non-rigid "
       "ICP from the mean shape, no learned prior")
      ("scale", po::value<std::string>()->default_value("keep"),
       "keep: the scan's size is anatomy (a rigid pose); fit: a similarity pose that also removes a scale (unknown or "
       "uncalibrated camera scale); registration.csv records it")
      ("scan-mm-per-unit", po::value<double>(), "the scans' unit in mm (1: a camera's scans in mm; 10: cm; 1000: m), for a "
       "model that records its unit; the scans and their landmarks are converted to the model's unit (default: they are "
       "in the model's unit already)")
      ("noise-mm", po::value<double>()->default_value(0.5), "the scan's expected noise (mm): the floor of every match cut-off and the prior fit's residual scale")
      ("max-distance-mm", po::value<double>()->default_value(30.0), "scan matches within this distance are trusted whatever the median distance; "
       "farther ones only within 3 x the median (holes and crops are rejected by the boundary test, not by distance)")
      ("prior-weight", po::value<double>()->default_value(1e-3), "lambda of the prior fit's  mean r^2 / (2 noise^2) + lambda |z|^2 (z in code sd)")
      ("robust-fit", po::value<std::string>()->default_value("off"), "on: the prior fit weighs each match by a Cauchy "
       "function of its residual (scale 1.5 x the median, at least 3 x --noise-mm), so hair, a collar or anatomy the model "
       "lacks pull as little as noise; for real scans with such parts, with --fit-regions (measured: the two real captures' "
       "landmarks 0.1-1.0 mm closer); off: every trusted match counts fully (better on clean scans: 0.32 against 0.70 mm "
       "on camera-like scans of the training population)")
      ("prior-iterations", po::value<int>()->default_value(RegistrationOptions().prior_iterations), "Gauss-Newton steps of the prior fit (each moves the code and the pose together)")
      ("fit-regions", po::value<std::string>(), "comma-separated regions of the model whose vertices the pose and the prior fit "
       "match (default: all): the anatomy the scans show as it is, e.g. a face model's face regions when the scans have hair "
       "over the scalp, a collar at the neck or ears cut off; every vertex is still refined onto the scan. Only for such "
       "scans: on a clean scan it costs accuracy (measured on a 64,000-vertex scan of the training population: 0.16 -> "
       "0.24 mm on the face), since the other regions' codes are then held by the prior alone")
      ("features", po::value<std::string>()->default_value("off"),
       "on: after the prior fit, move the correspondence along the surface towards scan points of matching local shape "
       "(the heights above the local surface at --feature-radii-mm), as a smooth field; for scans whose shape the model's "
       "population does not span; off: the prior alone places the vertices along the surface")
      ("feature-radii-mm", po::value<std::string>()->default_value("4,8,16"), "radii of the local shape descriptors (mm)")
      ("feature-search-mm", po::value<std::string>()->default_value("8,5,3"), "search radius around each vertex's closest scan point, per pass (mm)")
      ("feature-smoothness", po::value<std::string>()->default_value("100,50,25"), "smoothness of the field per pass (one per search radius)")
      ("feature-temperature", po::value<double>()->default_value(0.5), "temperature of the descriptor term in the soft match (smaller: sharper)")
      ("stiffness", po::value<std::string>()->default_value("50,20,10,5,2"), "non-rigid ICP stiffness schedule (decreasing; normalised frame)")
      ("scan-points", po::value<int>()->default_value(6000), "scan vertices used for the pose and the scan-to-template term (evenly subsampled)")
      ("flag-distance-mm", po::value<double>()->default_value(1.0), "flag a fit whose median surface distance is above this")
      ("flag-support", po::value<double>()->default_value(0.6), "flag a fit where less than this share of the template is supported by the scan")
      ("truth", po::value<std::string>(), "folder of the true <subject>.ply in correspondence (synthetic tests): adds the correspondence error (after a rigid Procrustes fit) and the mean eigenprojection code error in sd")
      ("truth-vertices", po::value<std::string>(), "with --truth: CSV vertex[,supported] of the template vertices where the "
       "truth is known (e.g. a transferred population's support.csv restricted to the face); the rigid fit and the errors use "
       "only those")
      ("landmarks", po::value<std::string>(), "CSV subject,name,x,y,z (name,x,y,z for one scan) of landmarks on the scans, in "
       "their own frame and units: a scan's pose starts from the fit of its landmarks to the template's of the same names "
       "(any pose, even upside down) instead of the pose search; registration.csv adds landmark_distance (registered mesh "
       "to the scan's landmarks). Scans without landmarks are searched and say so")
      ("evaluate-landmarks", po::value<std::string>(), "annotated landmarks to measure the registration with, never used by "
       "the fit (CSV subject,name,x,y,z or name,x,y,z, or a menpo .ljson whose 68 points are named ibug1..ibug68): "
       "landmark_errors.csv gives per landmark (and its iBUG group) the distance from the registered mesh's landmark vertex "
       "and from the mean shape's to the annotation after a rigid fit of the point sets; registration.csv their means")
      ("template-landmarks", po::value<std::string>(), "CSV name,vertex (0-based) of the template's landmarks (default: the "
       "model's, from prepare --template-landmarks)")
      ("posed-scans", po::bool_switch(), "also write <subject>_scan.ply: the scan moved into the model's frame (to view the "
       "registered mesh over it: render --mesh S_scan.ply --overlay S.ply)")
      ("skip-bad", po::bool_switch(), "skip scans that cannot be registered, listing them in rejected.csv");
  add_mm_per_unit_option(o);
  add_threads_option(o, "threads (0: all cores): that many scans are registered at once, each in its own thread (a single scan uses them for its closest points and LibTorch); the outputs do not depend on the number");
  add_device_option(o);
  add_force_option(o);
  return o;
}

RegisterOptions register_options(const po::variables_map& vm) {
  RegisterOptions r;
  r.model_dir = vm["model"].as<std::string>();
  r.out = vm["out"].as<std::string>();
  r.fit.stages = parse_fit_stages(vm["fit"].as<std::string>());
  r.fit.fit_scale = choice_option(vm, "scale", {"keep", "fit"}) == "fit";
  r.noise_mm = vm["noise-mm"].as<double>();
  r.max_distance_mm = vm["max-distance-mm"].as<double>();
  r.fit.prior_weight = vm["prior-weight"].as<double>();
  r.fit.prior_iterations = vm["prior-iterations"].as<int>();
  r.fit.robust_prior_fit = choice_option(vm, "robust-fit", {"on", "off"}) == "on";
  r.fit.nicp.stiffness = parse_double_list(vm["stiffness"].as<std::string>(), "--stiffness");
  if (vm.count("fit-regions")) {
    r.fit_regions = parse_name_list(vm["fit-regions"].as<std::string>());
    if (r.fit_regions.empty()) throw UsageError("--fit-regions needs at least one region name");
  }
  r.fit.features = choice_option(vm, "features", {"on", "off"}) == "on";
  r.feature_radii_mm = parse_double_list(vm["feature-radii-mm"].as<std::string>(), "--feature-radii-mm");
  r.feature_search_mm = parse_double_list(vm["feature-search-mm"].as<std::string>(), "--feature-search-mm");
  r.fit.feature.smoothness = parse_double_list(vm["feature-smoothness"].as<std::string>(), "--feature-smoothness");
  r.fit.feature.temperature = vm["feature-temperature"].as<double>();
  r.fit.scan_points = vm["scan-points"].as<int>();
  r.mm_per_unit = mm_per_unit_option(vm);
  if (vm.count("scan-mm-per-unit")) r.scan_mm_per_unit = vm["scan-mm-per-unit"].as<double>();
  r.flag_distance_mm = vm["flag-distance-mm"].as<double>();
  r.flag_support = vm["flag-support"].as<double>();
  if (vm.count("truth")) r.truth = vm["truth"].as<std::string>();
  if (vm.count("truth-vertices")) r.truth_vertices = vm["truth-vertices"].as<std::string>();
  if (vm.count("landmarks")) r.landmarks = vm["landmarks"].as<std::string>();
  if (vm.count("template-landmarks")) r.template_landmarks = vm["template-landmarks"].as<std::string>();
  if (vm.count("evaluate-landmarks")) r.evaluate_landmarks = vm["evaluate-landmarks"].as<std::string>();
  r.skip_bad = vm["skip-bad"].as<bool>();
  r.write_posed_scans = vm["posed-scans"].as<bool>();
  r.force = vm["force"].as<bool>();
  set_runtime_options(vm, r);
  return r;
}

int register_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o = register_option_table();
  po::positional_options_description positional;
  positional.add("files", -1);
  po::variables_map vm;
  if (!parse_options("register", "--model MODEL_DIR (--scans DIR | --subjects CSV | FILE...) --out DIR [...]",
                     "Brings raw scans (any topology and vertex order, holes, crops, any pose) into the model's template\n"
                     "correspondence and frame: a multi-start pose search against the mean shape, the trained generator's\n"
                     "code fitted to the scan (the learned prior), then each vertex moved along its normal onto the scan\n"
                     "(--fit prior+normal, the default; prior+nicp and nicp are free-form). Vertices the scan does not cover\n"
                     "stay where the prior puts them and are marked supported=0 in <subject>_fit.ply.\n"
                     "A cohort across processes or nodes: `mpirun -n R ledvae register ...` shares the scans among the\n"
                     "ranks (each registers --threads at once) and writes what one process writes, byte for byte; the\n"
                     "output folder must be on a file system every rank sees.",
                     o, args, vm, &positional))
    return 0;
  const std::vector<std::string> files = vm.count("files") ? vm["files"].as<std::vector<std::string>>() : std::vector<std::string>();
  const int sources = static_cast<int>(vm.count("scans")) + static_cast<int>(vm.count("subjects")) + (files.empty() ? 0 : 1);
  if (sources != 1) throw UsageError("give exactly one of --scans, --subjects or scan files");
  RegisterOptions r = register_options(vm);
  if (vm.count("scans")) r.scans = list_mesh_folder(vm["scans"].as<std::string>(), true);
  else if (vm.count("subjects")) r.scans = read_subjects_csv(vm["subjects"].as<std::string>());
  else r.scans = dataset_from_files(files);
  const RegisterReport report = register_scans(r);
  if (report.rank != 0) return 0;
  std::printf("registered %d scans (%d rejected, %d flagged as poor fits) into %s in %.1fs (%s fit, distances in %s)\n",
              report.registered, report.rejected, report.flagged, r.out.string().c_str(), report.seconds,
              fit_stages_name(r.fit.stages), report.unit.c_str());
  return 0;
}

namespace {

Eigen::Vector3d parse_three(const std::string& text, const std::string& option) {
  const std::vector<double> values = parse_double_list(text, option);
  if (values.size() != 3) throw UsageError(option + " '" + text + "': expected three comma-separated numbers");
  return {values[0], values[1], values[2]};
}

}  // namespace

int simulate_scan_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  o.add_options()
      ("mesh", po::value<std::string>()->required(), "mesh (in template correspondence; it stays the truth)")
      ("out", po::value<std::string>()->required(), "the raw scan to write: .ply, .obj or .stl")
      ("vertices", po::value<int>()->default_value(25000), "re-mesh isotropically to about this many vertices (0: keep the topology)")
      ("views", po::value<int>()->default_value(0), "keep only what cameras at this many positions spread evenly around the mesh see (20: an all-round scanner, which never sees the inside of the mouth or the backs of the eyeballs); 0: every face")
      ("noise", po::value<double>()->default_value(0.0), "normal noise, standard deviation (mesh units)")
      ("holes", po::value<int>()->default_value(0), "discs of surface removed around random vertices")
      ("hole-radius", po::value<double>()->default_value(0.0), "their radius (mesh units)")
      ("remove", po::value<double>()->default_value(0.0), "share of the surface removed as one patch")
      ("crop", po::value<double>()->default_value(0.0), "share of the extent along --crop-axis removed from its low end")
      ("crop-axis", po::value<std::string>()->default_value("y"), "x, y or z")
      ("rotate", po::value<std::string>()->default_value("0,0,0"), "degrees about x, then y, then z (about the centroid)")
      ("translate", po::value<std::string>()->default_value("0,0,0"), "then a translation (mesh units)")
      ("scale", po::value<double>()->default_value(1.0), "and a scale about the centroid")
      ("no-shuffle", po::bool_switch(), "keep the re-mesh's vertex and face order")
      ("template-landmarks", po::value<std::string>(), "with --landmarks-out: CSV name,vertex of template landmarks")
      ("landmarks-out", po::value<std::string>(), "write those landmarks on the scan (the mesh's landmark vertices, moved with "
       "it, with --landmark-noise) as CSV subject,name,x,y,z, the subject being --out's file name without extension")
      ("landmark-noise", po::value<double>()->default_value(0.0), "standard deviation of each landmark coordinate (mesh units; "
       "hand-placed landmarks: about 2 mm)")
      ("seed", po::value<unsigned long long>()->default_value(1), "random seed (noise, holes, order)");
  po::variables_map vm;
  if (!parse_options("simulate-scan", "--mesh MESH --out SCAN.(ply|obj|stl) [...]",
                     "Makes a mesh in template correspondence look like a raw camera scan: its own topology, noise,\n"
                     "holes, a crop, a pose, shuffled order. For testing `register` against a known truth.",
                     o, args, vm))
    return 0;
  ScanSimulation s;
  s.vertices = vm["vertices"].as<int>();
  if (s.vertices < 0) throw UsageError("--vertices must not be negative");
  s.views = vm["views"].as<int>();
  if (s.views < 0) throw UsageError("--views must not be negative");
  s.noise = vm["noise"].as<double>();
  s.holes = vm["holes"].as<int>();
  s.hole_radius = vm["hole-radius"].as<double>();
  s.remove_fraction = vm["remove"].as<double>();
  s.crop_fraction = vm["crop"].as<double>();
  if (s.noise < 0 || s.holes < 0 || s.hole_radius < 0 || s.remove_fraction < 0 || s.remove_fraction >= 1 || s.crop_fraction < 0 ||
      s.crop_fraction >= 1)
    throw UsageError("--noise, --holes and --hole-radius must not be negative; --remove and --crop must be in [0, 1)");
  s.crop_axis = choice_option(vm, "crop-axis", {"x", "y", "z"})[0] - 'x';
  s.rotation_degrees = parse_three(vm["rotate"].as<std::string>(), "--rotate");
  s.translation = parse_three(vm["translate"].as<std::string>(), "--translate").transpose();
  s.scale = vm["scale"].as<double>();
  if (!(s.scale > 0)) throw UsageError("--scale must be positive");
  s.shuffle = !vm["no-shuffle"].as<bool>();
  s.seed = vm["seed"].as<unsigned long long>();
  const std::string out = vm["out"].as<std::string>();
  if (vm.count("landmarks-out") != vm.count("template-landmarks")) throw UsageError("--landmarks-out and --template-landmarks go together");
  if (!(vm["landmark-noise"].as<double>() >= 0)) throw UsageError("--landmark-noise must not be negative");
  const Mesh truth = read_mesh(vm["mesh"].as<std::string>());
  const SimulatedScan scan = simulate_scan(truth, s);
  const std::string ext = lower_extension(out);
  if (ext == "stl") write_stl(out, scan.scan);
  else if (ext == "obj") write_obj(out, scan.scan);
  else if (ext == "ply") write_ply(out, scan.scan);
  else throw UsageError("--out '" + out + "': expected a .ply, .obj or .stl file");
  std::printf("wrote %s: %d vertices, %d faces\n", out.c_str(), scan.scan.vertex_count(), scan.scan.face_count());
  if (vm.count("landmarks-out")) {
    const TemplateLandmarks on_template = read_template_landmarks(vm["template-landmarks"].as<std::string>(), truth.vertex_count());
    const ScanLandmarks on_scan = landmarks_on_scan(truth, scan.motion, on_template, vm["landmark-noise"].as<double>(), s.seed);
    write_scan_landmarks(vm["landmarks-out"].as<std::string>(), std::filesystem::path(out).stem().string(), on_scan);
    std::printf("wrote %s: %zu landmarks\n", vm["landmarks-out"].as<std::string>().c_str(), on_scan.names.size());
  }
  return 0;
}

}  // namespace ledvae
