// `ledvae study normative`: options onto NormativeOptions, run_normative, the per-block fit on stdout.
#include <cstdio>
#include <iostream>

#include "analysis/core/errors.h"
#include "cli/command_options.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "studies/normative_study.h"

namespace ledvae {

namespace {

po::options_description normative_option_table() {
  po::options_description o("options");
  o.add_options()
      ("reference", po::value<std::string>()->required(), "codes CSV of the reference cohort (ledvae encode)")
      ("reference-subjects", po::value<std::string>()->required(), "subjects CSV of the reference cohort: subject, the --age column and the --covariates")
      ("age", po::value<std::string>()->default_value("age"), "the column of ages (any unit: the model file records the name; profiles give ages in it)")
      ("covariates", po::value<std::string>()->default_value(""), "further columns, comma-separated: numeric ones enter linearly, any other "
       "as its levels (the first in sorted order the baseline), e.g. sex,site")
      ("max-age-df", po::value<int>()->default_value(6), "the most degrees of freedom of the natural cubic spline in age of each block's mean; "
       "the number is chosen by 5-fold cross-validation from 1 (a straight line) to this")
      ("spread-df", po::value<int>()->default_value(2), "degrees of freedom of the spline in age of each block's spread (log scale); 0: the "
       "same spread at every age");
  add_out_option(o, "results/normative");
  add_force_option(o);
  return o;
}

}  // namespace

int normative_study_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o = normative_option_table();
  po::variables_map vm;
  if (!parse_options("study normative", "--reference codes.csv --reference-subjects subjects.csv [--age age] [--covariates sex] [--out DIR]",
                     "Fits a normative model of every region's codes, and of all latents together, over age and covariates:\n"
                     "per block y = B'x + sqrt(g(age)) e, e ~ N(0, S), x a natural cubic spline of age (degrees of freedom by\n"
                     "cross-validation) and the covariates, g the spread's change with age. A new subject's percentile is\n"
                     "exact for a new draw when g is known (Hotelling's T^2 against the predictive distribution, an F).\n"
                     "Writes normative.json (the model file), fit.csv, bands.csv (growth charts: the mean and 95 % band\n"
                     "over age at the covariates' baseline) and summary.json.",
                     o, args, vm))
    return 0;
  NormativeOptions n;
  n.reference = vm["reference"].as<std::string>();
  n.reference_subjects = vm["reference-subjects"].as<std::string>();
  n.age = vm["age"].as<std::string>();
  n.covariates = parse_name_list(vm["covariates"].as<std::string>());
  n.fit.max_age_df = vm["max-age-df"].as<int>();
  n.fit.spread_df = vm["spread-df"].as<int>();
  if (n.fit.max_age_df < 1) throw UsageError("--max-age-df must be at least 1");
  if (n.fit.spread_df < 0) throw UsageError("--spread-df must be 0 or more");
  n.out = vm["out"].as<std::string>();
  n.force = vm["force"].as<bool>();
  n.command_line = command_line;
  const StudyResult<NormativeSummary> r = run_normative(n);
  const NormativeSummary& s = r.summary;
  std::printf("normative model from %zu reference subjects, %s %.4g to %.4g\n", s.reference_n, s.age.c_str(), s.age_min, s.age_max);
  std::printf("%-14s %8s %8s %10s %10s %14s\n", "block", "latents", "age df", "spread df", "error df", "spread ratio");
  for (const NormativeSummary::Block& b : s.blocks)
    std::printf("%-14s %8d %8d %10d %10.0f %14.2f\n", b.name.c_str(), b.latents, b.age_df, b.spread_df, b.error_df, b.spread_ratio);
  if (!s.all_note.empty()) std::printf("no model of all latents at once: %s\n", s.all_note.c_str());
  std::cout << "model: " << (r.folder / "normative.json").string() << "\nresults: " << r.folder.string() << "\n";
  return 0;
}

}  // namespace ledvae
