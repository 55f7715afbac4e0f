// `ledvae study traversals`: options onto TraversalOptions, run_traversals, the in-region shares on stdout.
#include <cstdio>
#include <iostream>

#include "cli/commands.h"
#include "cli/options.h"
#include "studies/traversal_study.h"

namespace ledvae {

namespace {

void print_traversals(const TraversalResult& result) {
  const TraversalSummary& s = result.summary;
  std::printf("%d latents traversed over +-%g: mean in-region share of the displacement %.3f (chance %.3f); "
              "mean displacement of the own region %.4g %s\n",
              s.latents, s.range, s.mean_in_region_share, s.chance_share, s.mean_own_region_distance, s.unit.c_str());
  for (const std::string& region : result.regions)
    std::printf("  %-14s %.3f\n", region.c_str(), s.in_region_share_by_region.at(region));
  if (s.mean_own_region_factor_share)
    std::printf("true factors: mean share of each latent's factor movement in its own region's factors %.3f\n",
                *s.mean_own_region_factor_share);
  std::cout << "results: " << result.folder.string() << "\n";
}

}  // namespace

int traversal_study_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "trained model directory")
      ("range", po::value<double>()->default_value(3.0), "traverse each latent from -range to +range (in code units)");
  add_mm_per_unit_option(o);
  add_out_option(o, "results/traversals");
  o.add_options()
      ("factors", po::value<std::string>()->default_value(""),
       "factors.csv of the population the model was trained on (ledvae synth): also report which true factors each latent moves")
      ("figure-size", po::value<int>()->default_value(220), "pixel size of one render in the per-region grids");
  add_force_option(o);
  add_threads_option(o, "LibTorch threads (0: all cores)");
  add_device_option(o);
  po::variables_map vm;
  if (!parse_options("study traversals", "--model MODEL_DIR [--range 3] [--factors factors.csv] [--out DIR]",
                     "For each latent: the per-vertex distance between G(+range e_i) and G(-range e_i) (in mm when the\n"
                     "model knows its unit, else in model units; summary.json says which), its mean over\n"
                     "every region (matrix.csv), and the share of that displacement inside the latent's own region\n"
                     "(results.csv; summary.json holds the mean share). distances.npy (latents x vertices, float32)\n"
                     "holds the fields for heat maps. With --factors, the traversal displacement is regressed on the\n"
                     "true factors' displacement fields (fitted on the model's training meshes): factor_moves.csv\n"
                     "gives each factor's change from -range to +range, results.csv the factor that moves most and\n"
                     "the share of the movement (sum of squares) in the latent's own region's factors. With an X\n"
                     "display: traversal_<region>.png (G(-range e_i), G(+range e_i) and the distance map per latent)\n"
                     "and traversal_distances.png (the paper's traversal plot).",
                     o, args, vm))
    return 0;
  TraversalOptions t;
  t.model_dir = vm["model"].as<std::string>();
  t.range = vm["range"].as<double>();
  t.mm_per_unit = mm_per_unit_option(vm);
  t.out = vm["out"].as<std::string>();
  t.factors = vm["factors"].as<std::string>();
  t.figure_size = vm["figure-size"].as<int>();
  t.force = vm["force"].as<bool>();
  set_runtime_options(vm, t);
  t.command_line = command_line;
  print_traversals(run_traversals(t));
  return 0;
}

}  // namespace ledvae
