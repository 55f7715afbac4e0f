// `ledvae study change`: options onto ChangeOptions, run_change, the per-region table on stdout.
#include <cstdint>
#include <cstdio>
#include <iostream>

#include "analysis/core/errors.h"
#include "analysis/shape/model_directory.h"
#include "cli/command_options.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "studies/change_study.h"

namespace ledvae {

namespace {

po::options_description change_option_table() {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "trained model directory")
      ("before", po::value<std::string>()->required(), "the earlier scan: a mesh in the model's template correspondence (or a raw scan with --register)")
      ("after", po::value<std::string>()->required(), "the later scan, the same way")
      ("retest-first", po::value<std::string>()->required(), "codes CSV (ledvae encode, this model) of the first scans of a test-retest "
       "cohort: subjects scanned twice with no real change between, registered and encoded as --before and --after are; the noise "
       "the change is measured against (at least latents per region + 1 subjects; 30 or more for a test with good power)")
      ("retest-second", po::value<std::string>()->required(), "codes CSV of the same subjects' second scans (matched by subject id)")
      ("retest-first-regions", po::value<std::string>(), "register's regions.csv of the test-retest cohort's first scans: per region "
       "only the subjects registered reliably there in both scans measure the noise (as only such a region of the patient is called "
       "changed); recommended")
      ("retest-second-regions", po::value<std::string>(), "register's regions.csv of their second scans")
      ("subject", po::value<std::string>(), "the subject's id in --before-regions and --after-regions (default: each scan's file stem)")
      ("align", po::value<std::string>()->default_value("model"), "model: what the model was prepared with; or none, rigid or "
       "similarity alignment to the model's mean shape (as the test-retest codes were encoded)")
      ("register", po::bool_switch(), "--before and --after are raw scans (any topology, holes, any pose; also STL): register each "
       "into the template's correspondence first, as `ledvae register` does with its defaults; the results also get "
       "before_registered.ply, after_registered.ply, their fit.ply and figures; --align is not used")
      ("before-regions", po::value<std::string>(), "register's regions.csv of --before when it was registered earlier: a region "
       "either registration cannot vouch for (too little of it supported by the scan, or too far from it) is marked so and never "
       "called changed (with --register the study measures this itself)")
      ("after-regions", po::value<std::string>(), "register's regions.csv of --after, the same way")
      ("bootstrap", po::value<int>()->default_value(2000), "draws of the parametric bootstrap that calibrates the heavy-tailed "
       "test (registration noise has a heavier tail than the normal: a scan now and then slides a small region); at least 400, "
       "or 0 for the normal test alone (exact only when the noise is normal; it calls unchanged faces changed too often otherwise)")
      ("seed", po::value<std::uint64_t>()->default_value(20261224), "seed of the bootstrap (same seed, same p-values on any number of threads)");
  add_study_scan_unit_option(o);
  add_mm_per_unit_option(o);
  add_out_option(o, "results/change");
  add_force_option(o);
  add_threads_option(o, "threads of LibTorch and of the bootstrap (0: all cores)");
  add_device_option(o);
  return o;
}

void print_change(const ChangeResult& result) {
  const ChangeSummary& s = result.summary;
  std::printf("change from %s to %s against %zu test-retest subjects\n", s.before.c_str(), s.after.c_str(), s.retest_n);
  std::printf("%-14s %10s %12s %10s %16s  %s\n", "region", "T^2", "percentile", "Holm p", ("median change " + s.unit).c_str(), "");
  for (const ChangeRegion& r : s.regions)
    std::printf("%-14s %10.2f %12.1f %10.3g %16.3g  %s%s%s\n", r.region.c_str(), r.t2, r.percentile, r.holm_p, r.displacement_median,
                r.changed ? "changed" : "", r.registration == "unreliable" ? "unreliable registration (not called changed)" : "", r.note.c_str());
  std::printf("largest vertex change %.3g %s (rigid fit RMS %.3g %s); a region changed when its Holm-adjusted p across the regions "
              "is below 0.05 against the test-retest noise\n",
              s.max_displacement, s.unit.c_str(), s.rigid_rms, s.unit.c_str());
  std::cout << "results: " << result.folder.string() << "\n";
}

}  // namespace

int change_study_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o = change_option_table();
  po::variables_map vm;
  if (!parse_options("study change", "--model MODEL_DIR --before A --after B --retest-first codes1.csv --retest-second codes2.csv [--register]",
                     "One subject's change between two scans. Per region: the code change d, its Hotelling T^2 against the\n"
                     "covariance S of a test-retest cohort's no-change differences (T^2 = d' S^-1 d, exact F with the cohort's\n"
                     "size n: T^2 (n - k + 1) / (k n) ~ F(k, n - k + 1) for k latents) and a multivariate t fitted to those\n"
                     "differences, its tail calibrated by a parametric bootstrap (--bootstrap); p is the larger of the two,\n"
                     "Holm across regions at 5 %; per latent the change and its no-change 95 % interval; the displacement\n"
                     "between the two meshes (mm when the model knows its unit) after a rigid fit of the later onto the earlier.",
                     o, args, vm))
    return 0;
  ChangeOptions c;
  c.model_dir = vm["model"].as<std::string>();
  c.before = vm["before"].as<std::string>();
  c.after = vm["after"].as<std::string>();
  c.retest_first = vm["retest-first"].as<std::string>();
  c.retest_second = vm["retest-second"].as<std::string>();
  if (vm.count("retest-first-regions")) c.retest_first_regions = vm["retest-first-regions"].as<std::string>();
  if (vm.count("retest-second-regions")) c.retest_second_regions = vm["retest-second-regions"].as<std::string>();
  if (vm.count("subject")) c.subject = vm["subject"].as<std::string>();
  c.align = parse_align_option(vm["align"].as<std::string>());
  if (vm["register"].as<bool>()) c.registration = RegisterOptions();
  apply_study_scan_unit_option(vm, c.registration);
  if (vm.count("before-regions")) c.before_regions = vm["before-regions"].as<std::string>();
  if (vm.count("after-regions")) c.after_regions = vm["after-regions"].as<std::string>();
  c.mm_per_unit = mm_per_unit_option(vm);
  c.out = vm["out"].as<std::string>();
  c.force = vm["force"].as<bool>();
  c.bootstrap = vm["bootstrap"].as<int>();
  c.seed = vm["seed"].as<std::uint64_t>();
  set_runtime_options(vm, c);
  c.command_line = command_line;
  print_change(run_change(c));
  return 0;
}

}  // namespace ledvae
