// `ledvae study locality`: options onto LocalityOptions, the run, the table.
#include <cstdio>
#include <iostream>

#include "cli/commands.h"
#include "cli/options.h"
#include "studies/locality_study.h"

namespace ledvae {

int locality_study_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "model directory (prepared; trained for the mu codes)")
      ("codes", po::value<std::string>()->default_value(""), "comma-separated kinds to measure: eigenprojection, mu (default: "
       "eigenprojection, and mu when the model is trained)")
      ("modes", po::value<int>()->default_value(3), "natural modes per region (PCA of the region over the training split), each at +1 and -1 sd")
      ("bumps", po::value<int>()->default_value(4), "smooth random bumps per region along the normals, as large (RMS) as the first mode")
      ("meshes", po::value<int>()->default_value(40), "test meshes perturbed (the first of the test split)")
      ("fade-hops", po::value<int>()->default_value(3), "edges over which a perturbation fades to zero at its region's border")
      ("seed", po::value<std::uint64_t>()->default_value(1), "seed of the bumps");
  add_out_option(o, "results/locality", "results folder (matrix_<codes>.csv, results.csv, agreement.csv, locality_<codes>.png, summary.json)");
  add_force_option(o);
  add_threads_option(o);
  add_device_option(o);
  po::variables_map vm;
  if (!parse_options("study locality", "--model MODEL_DIR [--codes eigenprojection,mu] [--modes 3] [--bumps 4] [--meshes 40]",
                     "Perturbs one region at a time of the test meshes (along its natural modes and by smooth bumps,\n"
                     "faded to zero at its border, so no vertex outside it moves), encodes them, and reports the\n"
                     "regions x regions matrix of mean code change (in code standard deviations) and its off-diagonal\n"
                     "share (0: perfectly local); with mu codes also corr(mu, zhat) per region on the test split.",
                     o, args, vm))
    return 0;
  LocalityOptions s;
  s.model_dir = vm["model"].as<std::string>();
  for (const std::string& name : parse_name_list(vm["codes"].as<std::string>())) s.codes.push_back(parse_code_kind(name));
  s.modes = vm["modes"].as<int>();
  s.bumps = vm["bumps"].as<int>();
  s.meshes = vm["meshes"].as<int>();
  s.fade_hops = vm["fade-hops"].as<int>();
  s.seed = vm["seed"].as<std::uint64_t>();
  s.out = vm["out"].as<std::string>();
  s.force = vm["force"].as<bool>();
  set_runtime_options(vm, s);
  s.command_line = command_line;
  const LocalityResult r = run_locality_study(s);
  std::printf("%d test meshes x %d perturbations per region\n", r.summary.meshes, r.summary.perturbations_per_region);
  std::printf("%-16s %14s %12s %s\n", "codes", "off-diagonal", "own change", "largest leak");
  for (const LocalityCodes& c : r.summary.codes) {
    std::printf("%-16s %13.1f%% %9.3f sd ", c.codes.c_str(), 100 * c.off_diagonal_share, c.mean_own_change);
    if (c.largest_leak > 0) std::printf("%.3f sd (%s -> %s)\n", c.largest_leak, c.largest_leak_from.c_str(), c.largest_leak_to.c_str());
    else std::printf("none\n");
  }
  if (!r.summary.agreement.empty()) {
    std::printf("corr(mu, zhat) on the test split:");
    for (const RegionAgreement& a : r.summary.agreement) std::printf(" %s %.3f", a.region.c_str(), a.correlation);
    std::printf("\n");
  }
  std::cout << "results: " << r.folder.string() << "\n";
  return 0;
}

}  // namespace ledvae
