// `ledvae study eigenprojections` and `ledvae study normality`: options onto the option structs of
// studies/normality_studies.h, the run, and the one-line headline.
#include <iostream>

#include "analysis/core/errors.h"
#include "analysis/stats/multiplicity.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "studies/normality_studies.h"

namespace ledvae {

namespace {

void add_normality_test_options(po::options_description& o, const char* default_out) {
  add_out_option(o, default_out, "results folder (results.csv, blocks.csv, summary.json, ...)");
  add_force_option(o);
  o.add_options()
      ("adjust", po::value<std::string>()->default_value("bh"), "multiplicity adjustment of the q-values: bh, by, holm or bonferroni")
      ("q", po::value<double>()->default_value(0.05), "q-value threshold of the summary counts");
  add_threads_option(o);
}

void read_normality_test_options(const po::variables_map& vm, const std::string& command_line, NormalityTestOptions& o) {
  o.adjustment = parse_adjustment(vm["adjust"].as<std::string>());
  o.threads = threads_option(vm);
  o.out = vm["out"].as<std::string>();
  o.force = vm["force"].as<bool>();
  o.q = vm["q"].as<double>();
  o.command_line = command_line;
}

void print_headline(const NormalityStudyResult& r) {
  const NormalityCounts& n = r.summary.normality;
  const NormalityCounts::Columns& c = n.columns_rejecting;
  std::cout << n.columns << " columns x " << n.rows << " rows; rejecting normality at q < " << n.q_threshold
            << ": Shapiro-Wilk " << c.shapiro_wilk << ", Anderson-Darling " << c.anderson_darling << ", D'Agostino-Pearson "
            << c.dagostino_pearson << ", Lilliefors " << c.lilliefors << "; blocks (Mardia / Henze-Zirkler): "
            << n.blocks_rejecting.mardia << " / " << n.blocks_rejecting.henze_zirkler << " of " << n.blocks_tested
            << "\nresults: " << r.folder.string() << "\n";
}

}  // namespace

int eigenprojection_study_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "model directory (ledvae prepare; training not needed)")
      ("data", po::value<std::string>(), "a folder of meshes to study instead of the model's own dataset")
      ("subjects", po::value<std::string>(), "a subjects CSV (subject,file) to study instead of the model's own dataset")
      ("split", po::value<std::string>()->default_value("train"), "train, val, test or all (the model's own dataset only)");
  add_normality_test_options(o, "results/eigenprojections");
  po::variables_map vm;
  if (!parse_options("study eigenprojections", "--model MODEL_DIR [--data DIR | --subjects CSV] [--split train] [--out DIR]",
                     "For every selected local eigenprojection component (region, rank, eigenvalue index): moments, the\n"
                     "KS distance of the standardised values to N(0,1), Shapiro-Wilk, Anderson-Darling, D'Agostino-Pearson\n"
                     "and Lilliefors with q-values; per region Mardia and Henze-Zirkler. values.csv holds the standardised\n"
                     "projections themselves (one row per mesh), for figures.",
                     o, args, vm))
    return 0;
  if (vm.count("data") && vm.count("subjects")) throw UsageError("give --data or --subjects, not both");
  EigenprojectionOptions e;
  read_normality_test_options(vm, command_line, e);
  e.model_dir = vm["model"].as<std::string>();
  if (vm.count("data")) e.data = vm["data"].as<std::string>();
  if (vm.count("subjects")) e.subjects = vm["subjects"].as<std::string>();
  e.split = vm["split"].as<std::string>();
  print_headline(run_eigenprojection_study(e, Progress()));
  return 0;
}

int normality_study_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  o.add_options()
      ("table", po::value<std::string>()->required(), "CSV file; a `subject` column, if present, names the rows")
      ("columns", po::value<std::string>()->default_value(""), "comma-separated columns to test (default: every numeric column)");
  add_normality_test_options(o, "results/normality");
  po::variables_map vm;
  if (!parse_options("study normality", "--table FILE.csv [--columns a,b,c] [--out DIR]",
                     "Shapiro-Wilk, Anderson-Darling, D'Agostino-Pearson and Lilliefors per column with q-values; columns\n"
                     "named <block>_<k> also form multivariate blocks tested with Mardia and Henze-Zirkler.",
                     o, args, vm))
    return 0;
  NormalityOptions n;
  read_normality_test_options(vm, command_line, n);
  n.table = vm["table"].as<std::string>();
  n.columns = parse_name_list(vm["columns"].as<std::string>());
  print_headline(run_normality_study(n));
  return 0;
}

}  // namespace ledvae
