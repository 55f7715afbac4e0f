#include "studies/demo.h"

#include <chrono>
#include <cstdio>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/parallel.h"
#include "analysis/shape/model_directory.h"
#include "encoder/trainer.h"
#include "studies/compare_study.h"
#include "studies/normality_studies.h"
#include "studies/profile_study.h"
#include "analysis/io/mesh_io.h"
#include "analysis/synthetic/raw_scan.h"
#include "studies/report.h"
#include "studies/traversal_study.h"
#include "workflows/encode.h"
#include "studies/locality_study.h"
#include "workflows/populations.h"
#include "workflows/prepare.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

std::string printed(const char* format, double a, double b = 0, double c = 0, double d = 0) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, format, a, b, c, d);
  return buffer;
}

std::string joined(const std::vector<std::string>& names) {
  std::string text;
  for (const auto& n : names) text += (text.empty() ? "" : ", ") + n;
  return text.empty() ? "none" : text;
}

struct DemoPaths {
  fs::path out, phantom, palette, population, cohort, patient, model, codes, results;
  explicit DemoPaths(const fs::path& o)
      : out(o), phantom(o / "phantom" / "phantom.ply"), palette(o / "phantom" / "palette.csv"), population(o / "population"),
        cohort(o / "cohort"), patient(o / "patient"), model(o / "model"), codes(o / "cohort_codes.csv"), results(o / "results") {}
};

// Steps 1-2: the phantom, the training population, the cohort (nose factor 1 shifted by +1.5 sd for
// the cases) and one patient (nose factor 1 at +4 sd).
SynthOptions write_populations(const DemoOptions& o, const DemoPaths& p, int threads, const Progress& progress) {
  progress.step("[1/9] phantom template");
  const int n = write_phantom(p.phantom.parent_path(), o.vertices, true);
  progress.step("      " + std::to_string(n) + " vertices, 12 regions: " + p.phantom.string());
  TemplateOptions to;
  to.palette = p.palette;
  const Template t = load_template(p.phantom, to);
  SynthOptions s;
  s.subjects = o.subjects;
  s.seed = o.seed;
  progress.step("[2/9] synthetic training population: " + std::to_string(s.subjects) + " subjects, " +
                std::to_string(s.factors_per_region) + " true factors per region");
  write_synthetic_population(t, s, p.population, true, threads);
  SynthOptions cohort = s, patient = s;
  cohort.subjects = o.cohort;
  cohort.seed = o.seed + 1000;
  cohort.shifts.push_back(parse_factor_shift("nose:1:1.5", t, s.factors_per_region));
  write_synthetic_population(t, cohort, p.cohort, true, threads);
  patient.subjects = 1;
  patient.seed = o.seed + 2000;
  patient.shifts.push_back(parse_factor_shift("nose:1:4", t, s.factors_per_region));
  write_synthetic_population(t, patient, p.patient, true, threads);
  progress.step("      and a cohort of " + std::to_string(cohort.subjects) +
                " (cases: nose factor 1 shifted by +1.5 sd), and one patient (nose factor 1 at +4 sd)");
  return s;
}

// Steps 3-5: prepare, a short training, encoding the cohort.
void prepare_train_encode(const DemoOptions& o, const DemoPaths& p, int threads, const Progress& progress) {
  progress.step("[3/9] prepare");
  PrepareOptions prepare;
  prepare.template_file = p.phantom;
  prepare.template_options.palette = p.palette;
  prepare.subjects_csv = p.population / "subjects.csv";
  prepare.out = p.model;
  prepare.eigen_k = 30;  // the phantom's smallest regions have about 40 vertices
  prepare.force = true;
  prepare.threads = threads;
  prepare.command_line = o.command_line;
  const PrepareReport report = prepare_model(prepare);
  std::printf("%s", format_prepare_summary(report).c_str());
  TrainOptions train;
  train.arch = Arch::LedVae;  // the paper's model, so that the locality study compares its mu with zhat
  progress.step("[4/9] train a short LED-VAE (" + std::string(encoder_kind_name(default_encoder(train.arch, train.preset))) +
                " encoder, " + std::to_string(o.epochs) + " epochs, batch 8, Adam 1e-3, alpha 1)");
  train.epochs = o.epochs;
  // A few minutes of CPU: smaller batches, a larger step and lighter smoothing than the 40-epoch
  // defaults, so that the short run visibly learns.
  train.batch_size = 8;
  train.lr = 1e-3;
  train.alpha = 1.0;
  train.seed = o.seed;
  train.threads = threads;
  train.command_line = o.command_line;
  const TrainReport trained = train_model(p.model, train);
  progress.step(printed("      %.0f iterations per epoch, %.1fs; last epoch: train loss %.4f, reconstruction %.4f",
                        trained.iterations_per_epoch, trained.seconds, trained.epochs.back().train_total,
                        trained.epochs.back().train_reconstruction));
  progress.step("[5/9] encode the cohort");
  EncodeOptions e;
  e.model_dir = p.model;
  e.scans = read_subjects_csv(p.cohort / "subjects.csv");
  e.out = p.codes;
  e.threads = threads;
  const EncodeReport encoded = encode_scans(e);
  progress.step("      " + std::to_string(encoded.encoded) + " subjects encoded into " + p.codes.string() + " (" +
                std::to_string(static_cast<int>(report.regions.size()) * prepare.selection.kappa) + " latents each)");
}

// What every study of the demo shares: its folder under results/ (replaced), the threads, provenance.
template <class StudyOptions>
StudyOptions demo_study(const DemoOptions& o, const DemoPaths& p, const std::string& folder, int threads) {
  StudyOptions s;
  s.out = p.results / folder;
  s.force = true;
  s.threads = threads;
  s.command_line = o.command_line;
  return s;
}

// Steps 6-9: the studies, each with its headline.
std::vector<fs::path> run_studies(const DemoOptions& o, const DemoPaths& p, const SynthOptions& population, int threads,
                                  const Progress& progress) {
  progress.step("[6/9] eigenprojection study (training split)");
  auto eig = demo_study<EigenprojectionOptions>(o, p, "eigenprojections", threads);
  eig.model_dir = p.model;
  const NormalityCounts n = run_eigenprojection_study(eig, progress).summary.normality;
  progress.step("      " + std::to_string(n.blocks_rejecting.mardia) + " of " + std::to_string(n.blocks_tested) +
                " regions reject multivariate normality (Mardia) at q < 0.05");
  progress.step("[7/9] latent traversals and locality: how much of each latent's displacement stays in its own region");
  auto trav = demo_study<TraversalOptions>(o, p, "traversals", threads);
  trav.model_dir = p.model;
  const size_t regions = ModelDirectory(p.model).read_manifest().at("regions").size();
  const size_t true_factors = regions * static_cast<size_t>(population.factors_per_region) + 1;
  if (ModelDirectory(p.model).split("train").names.size() > 2 * true_factors)  // enough meshes to fit the factors' fields
    trav.factors = p.population / "factors.csv";
  const TraversalSummary ts = run_traversals(trav).summary;
  progress.step(printed("      mean in-region share of a latent's displacement %.3f (chance %.3f)", ts.mean_in_region_share, ts.chance_share));
  progress.step("      locality: one region of the test meshes perturbed at a time; how much the codes of the others move");
  auto loc = demo_study<LocalityOptions>(o, p, "locality", threads);
  loc.model_dir = p.model;
  loc.meshes = 10;
  const LocalitySummary ls = run_locality_study(loc).summary;
  std::string shares;
  for (const LocalityCodes& c : ls.codes) shares += (shares.empty() ? "" : ", ") + c.codes + printed(" %.1f %%", 100 * c.off_diagonal_share);
  progress.step("      off-diagonal share of the code change: " + shares + printed("; smallest corr(mu, zhat) %.3f", ls.smallest_agreement));
  progress.step("[8/9] compare cases with controls, region by region (known difference: nose)");
  auto cmp = demo_study<CompareOptions>(o, p, "compare", threads);
  cmp.codes = p.codes;
  cmp.subjects = p.cohort / "subjects.csv";
  cmp.group = "group";
  cmp.reference = "control";
  cmp.permutations = o.permutations;
  cmp.model = p.model;
  progress.step("      regions with q < 0.05: " + joined(run_compare(cmp).summary.significant_at_q_0_05));
  progress.step("[9/9] normative profile of the patient, from a raw camera-like scan, against the cohort's controls");
  auto prof = demo_study<ProfileOptions>(o, p, "profile", threads);
  prof.model_dir = p.model;
  prof.reference = p.codes;
  prof.reference_subjects = p.cohort / "subjects.csv";
  prof.match = {{"group", "control"}};
  // The patient as a 3D camera would deliver it: its own topology, noise, holes, a cropped neck, another
  // pose, as STL; the profile registers it into the template's correspondence first.
  ScanSimulation camera;
  camera.vertices = 8000;
  camera.noise = 0.002;  // 0.2 mm: the phantom's unit is the decimetre
  camera.holes = 2;
  camera.hole_radius = 0.08;
  camera.crop_fraction = 0.05;
  camera.rotation_degrees = {10, 25, -5};
  camera.translation = {0.4, -0.2, 0.3};
  camera.seed = o.seed;
  write_stl(p.patient / "raw_scan.stl", simulate_scan(read_mesh(p.patient / "meshes" / "subject_00000.ply"), camera).scan);
  prof.scan = p.patient / "raw_scan.stl";
  prof.registration = RegisterOptions();
  prof.registration->mm_per_unit = 100;
  prof.subject = "patient";
  const ProfileSummary profile = run_profile(prof).summary;
  progress.step("      regions above the 99th percentile: " + joined(profile.above_99th) + "; deviating (Holm, 5 %): " +
                joined(profile.deviating));
  return {cmp.out, prof.out, loc.out, trav.out, eig.out};
}

}  // namespace

DemoResult run_demo(const DemoOptions& o, const Progress& progress) {
  const auto start = std::chrono::steady_clock::now();
  const DemoPaths p(o.out);
  const fs::path marker = o.out / ".ledvae-demo";
  if (fs::exists(o.out) && !fs::is_empty(o.out) && !fs::exists(marker))
    throw InputError(o.out.string() + ": exists and was not written by `ledvae demo`; choose another --out");
  fs::create_directories(o.out);
  write_file_atomically(marker, [](std::ostream& f) { f << "written by ledvae demo\n"; });
  const int threads = resolve_threads(o.threads);
  const SynthOptions population = write_populations(o, p, threads, progress);
  prepare_train_encode(o, p, threads, progress);
  const std::vector<fs::path> folders = run_studies(o, p, population, threads, progress);
  DemoResult r{p.model, p.results, o.out / "report.html", 0};
  write_report(folders, r.report, "ledvae demo", 60);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace ledvae
