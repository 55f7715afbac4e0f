// `ledvae study compare`: options onto CompareOptions, run_compare, the per-region table on stdout.
#include <cstdio>
#include <iostream>

#include "analysis/stats/multiplicity.h"
#include "analysis/core/errors.h"
#include "cli/command_options.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "studies/compare_study.h"

namespace ledvae {

po::options_description compare_option_table() {
  po::options_description o("options");
  o.add_options()
      ("codes", po::value<std::string>()->required(), "codes CSV (subject column + <region>_<k> columns), e.g. from ledvae encode")
      ("subjects", po::value<std::string>()->required(), "subjects CSV with a `subject` column, the group column and any covariates")
      ("group", po::value<std::string>()->required(), "column of --subjects holding the group labels")
      ("reference", po::value<std::string>(), "reference group level (default: the first level in sorted order)")
      ("covariates", po::value<std::string>()->default_value(""), "comma-separated covariate columns (numeric as is, others dummy-coded): MANCOVA")
      ("permutations", po::value<long>()->default_value(9999), "label permutations per region (0: none); p = (b + 1) / (m + 1)")
      ("seed", po::value<std::uint64_t>()->default_value(1), "seed of the permutations")
      ("shrinkage", po::bool_switch(), "Ledoit-Wolf shrinkage of the pooled covariance (two groups, no covariates; read the permutation p)")
      ("model", po::value<std::string>(), "trained model directory: also write decoded effect maps (effect_<level>.ply/.csv)")
      ("registration-regions", po::value<std::string>(), "register's regions.csv of the subjects' scans: per region, how many "
       "subjects' registrations are unreliable there (results.csv, summary.json); a region where more than "
       "--max-unreliable-share of them are is marked and not called significant")
      ("max-unreliable-share", po::value<double>()->default_value(CompareOptions().max_unreliable_share),
       "with --registration-regions: the share of subjects with an unreliable registration above which a region is marked");
  add_mm_per_unit_option(o);
  add_out_option(o, "results/compare");
  add_force_option(o);
  o.add_options()
      ("adjust", po::value<std::string>()->default_value("bh"), "multiplicity adjustment across regions (and across latents): bh, by, holm, bonferroni");
  add_threads_option(o);
  o.add_options()("device", po::value<std::string>()->default_value("cpu"), "cpu or cuda (for --model)");
  return o;
}

CompareOptions compare_options(const po::variables_map& vm, const std::string& command_line) {
  CompareOptions c;
  c.adjustment = parse_adjustment(vm["adjust"].as<std::string>());
  c.permutations = vm["permutations"].as<long>();
  c.threads = threads_option(vm);
  c.covariates = parse_name_list(vm["covariates"].as<std::string>());
  c.shrinkage = vm["shrinkage"].as<bool>();
  c.out = vm["out"].as<std::string>();
  c.force = vm["force"].as<bool>();
  c.codes = vm["codes"].as<std::string>();
  c.subjects = vm["subjects"].as<std::string>();
  c.group = vm["group"].as<std::string>();
  if (vm.count("reference")) c.reference = vm["reference"].as<std::string>();
  c.seed = vm["seed"].as<std::uint64_t>();
  if (vm.count("registration-regions")) c.registration_regions = vm["registration-regions"].as<std::string>();
  c.max_unreliable_share = vm["max-unreliable-share"].as<double>();
  if (vm.count("model")) c.model = vm["model"].as<std::string>();
  c.mm_per_unit = mm_per_unit_option(vm);
  c.device = parse_device(vm["device"].as<std::string>());
  c.command_line = command_line;
  return c;
}

namespace {

void print_compare(const CompareResult& r, const std::string& covariate_text) {
  const CompareSummary& s = r.summary;
  std::printf("%s by %s (reference %s), %s%s, %ld permutations\n", s.codes.c_str(), s.group.c_str(), s.reference.c_str(), s.test.c_str(),
              s.covariates.empty() ? "" : (", covariates " + covariate_text).c_str(), s.permutations);
  std::printf("%-14s %12s %10s %10s %10s\n", "region", "statistic", "p", "perm p", "q");
  for (const CompareRegion& region : r.regions)
    std::printf("%-14s %12.4g %10.3g %10.3g %10.3g%s\n", region.region.c_str(), region.statistic, region.p, region.permutation_p, region.q,
                region.registration_unreliable ? ("  registration unreliable for " + std::to_string(region.unreliable_registrations) +
                                                  " subjects (not called significant)").c_str()
                : region.q < 0.05 ? "  *" : "");
  if (s.p_values == "permutation")
    std::printf("p and q are permutation p-values: with a shrunk covariance T^2 does not follow the F distribution\n");
  std::cout << "results: " << r.folder.string() << "\n";
}

}  // namespace

int compare_study_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o = compare_option_table();
  po::variables_map vm;
  if (!parse_options("study compare", "--codes codes.csv --subjects subjects.csv --group COLUMN [--reference LEVEL] [--covariates a,b] [--model MODEL_DIR]",
                     "Per region: Hotelling's T^2 for two groups, one-way MANOVA (Pillai, Wilks) for more, the linear\n"
                     "model codes ~ group + covariates (MANCOVA) with --covariates; a permutation p-value (labels, or\n"
                     "Freedman-Lane residuals with covariates), q-values across regions, Welch t and Cohen's d per latent.",
                     o, args, vm))
    return 0;
  const CompareResult result = run_compare(compare_options(vm, command_line));
  print_compare(result, vm["covariates"].as<std::string>());
  return 0;
}

}  // namespace ledvae
