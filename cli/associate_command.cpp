// `ledvae study associate`: options onto AssociateOptions, run_associate, a summary line on stdout.
#include <chrono>
#include <cstdio>
#include <iostream>

#include "cli/commands.h"
#include "cli/options.h"
#include "studies/associate_study.h"

namespace ledvae {

namespace {

void add_associate_options(po::options_description& o) {
  o.add_options()
      ("codes", po::value<std::string>()->required(), "codes CSV (subject column + <region>_<k> columns)")
      ("genotypes", po::value<std::string>()->required(), "dosage CSV: subject, then one column per variant (0..2; empty or NA = missing, mean-imputed)")
      ("subjects", po::value<std::string>(), "subjects CSV holding the covariates")
      ("covariates", po::value<std::string>()->default_value(""), "comma-separated covariate columns of --subjects (numeric as is, others dummy-coded)")
      ("alpha", po::value<double>()->default_value(0.05), "family-wise level of the Bonferroni threshold over regions x variants");
  add_out_option(o, "results/associate");
  add_force_option(o);
  o.add_options()("chunk", po::value<int>()->default_value(4096), "variants per block of the vectorised computation");
  add_threads_option(o);
}

AssociateOptions associate_options(const po::variables_map& vm, const std::string& command_line) {
  AssociateOptions a;
  a.threads = threads_option(vm);
  a.covariates = parse_name_list(vm["covariates"].as<std::string>());
  a.chunk = vm["chunk"].as<int>();
  a.codes = vm["codes"].as<std::string>();
  a.genotypes = vm["genotypes"].as<std::string>();
  if (vm.count("subjects")) a.subjects = vm["subjects"].as<std::string>();
  a.alpha = vm["alpha"].as<double>();
  a.out = vm["out"].as<std::string>();
  a.force = vm["force"].as<bool>();
  a.command_line = command_line;
  return a;
}

void print_associate(const AssociateResult& r, double seconds) {
  const AssociateSummary& s = r.summary;
  std::printf("%zu regions x %zu variants (%ld monomorphic skipped), %ld subjects: %zu tests in %.1fs; Bonferroni threshold %.3g: "
              "%ld significant, %ld at q < 0.05\n", s.regions, s.variants, s.monomorphic_variants_skipped, s.subjects_analysed, s.tests,
              seconds, s.bonferroni_threshold, s.significant_bonferroni, s.significant_q_0_05);
  if (!s.top.empty())
    std::printf("strongest: %s x %s, r = %.3f, p = %.3g\n", s.top[0].region.c_str(), s.top[0].variant.c_str(), s.top[0].canonical_correlation,
                s.top[0].p);
  std::cout << "results: " << r.folder.string() << "\n";
}

}  // namespace

int associate_study_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  add_associate_options(o);
  po::variables_map vm;
  if (!parse_options("study associate", "--codes codes.csv --genotypes G.csv [--subjects S.csv --covariates age,sex] [--out DIR]",
                     "Per region and variant: canonical correlation of the codes with the dosage (covariates regressed out of\n"
                     "both), Wilks' Lambda, Rao's F and p; q-values (BH) across all tests and the Bonferroni threshold for\n"
                     "regions x variants. Subjects are those of --codes; every one needs a genotype row.",
                     o, args, vm))
    return 0;
  const auto start = std::chrono::steady_clock::now();
  const AssociateResult result = run_associate(associate_options(vm, command_line), Progress());
  print_associate(result, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return 0;
}

}  // namespace ledvae
