// `ledvae study interpolate`, `study swap` and `study manipulate`: options onto their option structs, the
// numbers that matter on stdout.
#include <cstdio>
#include <iostream>

#include "cli/commands.h"
#include "cli/options.h"
#include "studies/direct_manipulation.h"
#include "studies/latent_protocols.h"

namespace ledvae {

namespace {

void add_pair_options(po::options_description& o, const char* out, const char* from_help, const char* to_help) {
  o.add_options()
      ("model", po::value<std::string>()->required(), "trained model directory")
      ("split", po::value<std::string>()->default_value("test"), "the split of the model's dataset the subjects come from")
      ("from", po::value<std::string>()->default_value(""), from_help)
      ("to", po::value<std::string>()->default_value(""), to_help);
  add_mm_per_unit_option(o);
  add_out_option(o, out);
  o.add_options()("figure-size", po::value<int>()->default_value(200), "pixel size of one render in the grids (64..2000)");
  add_force_option(o);
  add_threads_option(o, "LibTorch threads (0: all cores)");
  add_device_option(o);
}

LatentPairOptions pair_options(const po::variables_map& vm, const std::string& command_line) {
  LatentPairOptions p;
  p.model_dir = vm["model"].as<std::string>();
  p.split = vm["split"].as<std::string>();
  p.from = vm["from"].as<std::string>();
  p.to = vm["to"].as<std::string>();
  p.mm_per_unit = mm_per_unit_option(vm);
  p.out = vm["out"].as<std::string>();
  p.figure_size = vm["figure-size"].as<int>();
  p.force = vm["force"].as<bool>();
  set_runtime_options(vm, p);
  p.command_line = command_line;
  return p;
}

void print_pair(const LatentPairResult& r, const char* what) {
  const LatentPairSummary& s = r.summary;
  std::printf("%s from %s to %s (mean distance %.4g %s): mean in-region share of each step's displacement %.3f (chance %.3f)\n",
              what, s.from.c_str(), s.to.c_str(), s.from_to_distance, s.unit.c_str(), s.mean_in_region_share, s.chance_share);
  std::printf("  %-14s %8s %12s %14s\n", "region", "share", "moved", "left to target");
  for (const RegionStep& g : s.regions)
    std::printf("  %-14s %8.3f %12.4g %14.4g\n", g.region.c_str(), g.in_region_share, g.region_mean_displacement, g.target_distance_in_region);
  std::cout << "results: " << r.folder.string() << "\n";
}

}  // namespace

int interpolate_study_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  add_pair_options(o, "results/interpolate", "the start subject (default: the split's first)",
                   "the end subject (default: the split's mesh farthest from the start, the authors' rule)");
  o.add_options()("steps", po::value<int>()->default_value(12), "codes from z_from to z_to, both ends included");
  po::variables_map vm;
  if (!parse_options("study interpolate", "--model MODEL_DIR [--from SUBJECT] [--to SUBJECT] [--steps 12] [--out DIR]",
                     "The paper's interpolation: G of codes evenly spaced from the start subject's to\n"
                     "the end subject's (interpolation/, steps.csv with each step's distance to both ends), and the\n"
                     "progressive per-region replacement: region by region in model order, the start's codes of that\n"
                     "region set to the end's, cumulatively (replacement/). regions.csv gives, per replaced region, the\n"
                     "share of that step's displacement inside the region (1: only it moved; chance 1/regions), its\n"
                     "mean displacement and its distance left to the end subject. With an X display, interpolation.png\n"
                     "and replacement.png.",
                     o, args, vm))
    return 0;
  LatentPairOptions p = pair_options(vm, command_line);
  p.steps = vm["steps"].as<int>();
  print_pair(run_interpolation(p), "replacement");
  return 0;
}

int swap_study_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  add_pair_options(o, "results/swap", "the source subject (default: the split's first)",
                   "the subject whose region codes are swapped in (default: the split's second)");
  po::variables_map vm;
  if (!parse_options("study swap", "--model MODEL_DIR [--from SUBJECT] [--to SUBJECT] [--out DIR]",
                     "Latent swapping (as the authors' test code does it): for each region, the source's codes with that region's taken\n"
                     "from the other subject (swap/<region>.ply). regions.csv gives the share of the change inside the\n"
                     "swapped region (1: only it moved; chance 1/regions), its mean displacement and the distance left\n"
                     "to the other subject there. With an X display, swap.png: each swapped mesh and its distance maps\n"
                     "to the source and to the target.",
                     o, args, vm))
    return 0;
  print_pair(run_latent_swap(pair_options(vm, command_line)), "swap");
  return 0;
}

int manipulate_study_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "trained model directory")
      ("targets", po::value<std::string>()->required(), "CSV of vertex (0-based) and x,y,z (the target in model units, as "
       "meshes are written) or dx,dy,dz (a move from the start position, in mm when the unit is known, else units)")
      ("codes", po::value<std::string>()->default_value(""), "start from a subject's code in this codes CSV (ledvae encode)")
      ("subject", po::value<std::string>()->default_value(""), "the subject of --codes")
      ("iterations", po::value<int>()->default_value(50), "Adam iterations per edited region")
      ("lr", po::value<double>()->default_value(0.1), "Adam learning rate");
  add_mm_per_unit_option(o);
  add_out_option(o, "results/manipulate");
  o.add_options()("figure-size", po::value<int>()->default_value(260), "pixel size of one render in the grid (64..2000)");
  add_force_option(o);
  add_threads_option(o, "LibTorch threads (0: all cores)");
  add_device_option(o);
  po::variables_map vm;
  if (!parse_options("study manipulate", "--model MODEL_DIR --targets targets.csv [--codes codes.csv --subject S] [--out DIR]",
                     "Direct manipulation (the paper's min over z_w of |S G(z) - Y|^2): move the given vertices towards their targets by optimising\n"
                     "only the codes of the region(s) that own them (Adam; one optimisation per region when several\n"
                     "are touched), from the mean training code or a subject's. Writes initial.ply, edited.ply,\n"
                     "markers.ply, vertices.csv (distance to each target before and after) and summary.json with the\n"
                     "mean displacement inside the edited regions and outside them; manipulation.png with a display.",
                     o, args, vm))
    return 0;
  ManipulationOptions m;
  m.model_dir = vm["model"].as<std::string>();
  m.targets = vm["targets"].as<std::string>();
  m.codes = vm["codes"].as<std::string>();
  m.subject = vm["subject"].as<std::string>();
  m.iterations = vm["iterations"].as<int>();
  m.learning_rate = vm["lr"].as<double>();
  m.mm_per_unit = mm_per_unit_option(vm);
  m.out = vm["out"].as<std::string>();
  m.figure_size = vm["figure-size"].as<int>();
  m.force = vm["force"].as<bool>();
  set_runtime_options(vm, m);
  m.command_line = command_line;
  const ManipulationResult r = run_manipulation(m);
  const ManipulationSummary& s = r.summary;
  std::printf("%d vertices, regions optimised:", s.vertices);
  for (const std::string& region : s.regions) std::printf(" %s", region.c_str());
  std::printf("\nmean distance to the targets %.4g -> %.4g %s (max after %.4g); mean displacement inside the edited regions "
              "%.4g, in the other regions %.4g (ratio %.3f), on the borders between regions %.4g\n", s.mean_distance_before,
              s.mean_distance_after, s.unit.c_str(), s.max_distance_after, s.mean_displacement_inside, s.mean_displacement_outside,
              s.outside_to_inside, s.mean_displacement_border);
  std::cout << "results: " << r.folder.string() << "\n";
  return 0;
}

}  // namespace ledvae
