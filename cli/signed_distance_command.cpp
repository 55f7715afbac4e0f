// `ledvae study signed-distance`: options onto SignedDistanceStudyOptions, the run, the table.
#include <cstdio>
#include <iostream>

#include "cli/commands.h"
#include "cli/options.h"
#include "studies/signed_distance_study.h"

namespace ledvae {

int signed_distance_study_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "model directory (ledvae prepare; training not needed)")
      ("variants", po::value<std::string>()->default_value("norm,normal,xyz"), "comma-separated fields to compare: norm, normal, xyz")
      ("noise-mm", po::value<double>()->default_value(0.2), "vertex noise of the test-retest measure, mm per coordinate")
      ("seed", po::value<std::uint64_t>()->default_value(1), "seed of the noise");
  add_mm_per_unit_option(o);
  add_out_option(o, "results/signed-distance", "results folder (results.csv, components.csv, summary.json)");
  add_force_option(o);
  add_threads_option(o);
  po::variables_map vm;
  if (!parse_options("study signed-distance", "--model MODEL_DIR [--variants norm,normal,xyz] [--noise-mm 0.2]",
                     "Refits the model's local eigenprojections on its training split with each displacement field and\n"
                     "reports per field: Shapiro-Wilk rejections and excess kurtosis of the training components, the best\n"
                     "linear read-out of the test shapes from the projections (error / mean distance to the mean shape,\n"
                     "beside a PCA of as many components), and the test-retest shift of the projections under Gaussian\n"
                     "vertex noise (in training standard deviations).",
                     o, args, vm))
    return 0;
  SignedDistanceStudyOptions s;
  s.model_dir = vm["model"].as<std::string>();
  s.variants.clear();
  for (const std::string& name : parse_name_list(vm["variants"].as<std::string>())) s.variants.push_back(parse_signed_distance(name));
  s.noise_mm = vm["noise-mm"].as<double>();
  s.mm_per_unit = mm_per_unit_option(vm);
  s.seed = vm["seed"].as<std::uint64_t>();
  s.out = vm["out"].as<std::string>();
  s.force = vm["force"].as<bool>();
  s.threads = threads_option(vm);
  s.command_line = command_line;
  const SignedDistanceStudyResult r = run_signed_distance_study(s, Progress());
  std::printf("%d training, %d test meshes; noise %.3g mm = %.3g units; PCA read-out %.3f\n", r.summary.train, r.summary.test,
              r.summary.noise_mm, r.summary.noise_units, r.summary.pca_readout_error);
  std::printf("%-8s %10s %12s %10s %9s %11s\n", "variant", "SW p<0.05", "max kurtosis", "read-out", "retest", "retest max");
  for (const VariantMeasures& v : r.summary.variants)
    std::printf("%-8s %5d of %2d %12.2f %10.3f %9.3f %11.3f\n", v.variant.c_str(), v.shapiro_rejections, v.components,
                v.max_excess_kurtosis, v.readout_error, v.retest_mean_sd, v.retest_max_sd);
  std::cout << "results: " << r.folder.string() << "\n";
  return 0;
}

}  // namespace ledvae
