// `ledvae study profile`: options onto ProfileOptions, run_profile, the per-region table on stdout.
#include <cstdio>
#include <iostream>

#include "analysis/core/errors.h"
#include "analysis/shape/model_directory.h"
#include "cli/command_options.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "studies/profile_study.h"

namespace ledvae {

namespace {

// "sex=F,age_band" -> {sex, F}, {age_band, ""}: a bare column takes the subject's own value.
std::vector<MatchRule> parse_match(const std::string& text) {
  std::vector<MatchRule> rules;
  for (const std::string& item : parse_name_list(text)) {
    const size_t eq = item.find('=');
    if (eq == 0) throw UsageError("--match '" + item + "': expected column or column=value");
    rules.push_back(eq == std::string::npos ? MatchRule{item, ""} : MatchRule{item.substr(0, eq), item.substr(eq + 1)});
  }
  return rules;
}

void print_profile(const ProfileResult& result) {
  const ProfileSummary& s = result.summary;
  if (s.age)
    std::printf("%s at age %g against the normative model of %zu reference subjects\n", s.subject.c_str(), *s.age, s.reference_n);
  else
    std::printf("%s against %zu reference subjects%s\n", s.subject.c_str(), s.reference_n, s.match.empty() ? "" : (" (" + s.match + ")").c_str());
  std::printf("%-14s %12s %12s %10s  %s\n", "region", "Mahalanobis", "percentile", "Holm p", "flag");
  for (const ProfileRegionResult& r : result.regions)
    std::printf("%-14s %12.2f %12.1f %10.3g  %s%s%s\n", r.region.c_str(), r.mahalanobis, r.percentile, r.holm_p, r.flag.c_str(),
                r.deviates ? " deviates" : "", r.registration == "unreliable" ? " unreliable registration (not called deviating)" : "");
  const ProfileOmnibus& all = s.omnibus;
  if (all.computed)
    std::printf("all %d latents: Mahalanobis %.2f, percentile %.1f\n", all.latents, all.mahalanobis, all.percentile);
  else
    std::printf("all %d latents: %s\n", all.latents, all.note.c_str());
  if (s.screening != "ok") std::printf("screening: %s\n", s.screening.c_str());
  std::printf("percentiles are exact for a new draw from the reference (F); a region deviates when its Holm-adjusted p "
              "across the regions is below 0.05\n");
  std::cout << "results: " << result.folder.string() << "\n";
}

}  // namespace

po::options_description profile_option_table() {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "trained model directory")
      ("reference", po::value<std::string>(), "codes CSV of the reference cohort (ledvae encode); or --normative")
      ("normative", po::value<std::string>(), "instead of --reference: a normative model (`study normative`'s normative.json); each region "
       "is compared with its norm at the subject's --age and --covariate values (exact predictive percentile; ages outside the "
       "model's range are refused)")
      ("age", po::value<double>(), "with --normative: the subject's age, in the unit of the model's age column")
      ("covariate", po::value<std::vector<std::string>>()->composing(), "with --normative: NAME=VALUE of a covariate the model has "
       "(e.g. sex=M); repeat for each")
      ("reference-subjects", po::value<std::string>(), "subjects CSV of the reference cohort, for --match")
      ("match", po::value<std::string>()->default_value(""), "restrict the reference to subjects sharing these values: column=value, or a bare column for the --subject's own value in --reference-subjects (e.g. sex,age_band)")
      ("scan", po::value<std::string>()->required(), "the subject's mesh, in the model's template correspondence")
      ("subject", po::value<std::string>(), "the subject's id (default: the scan's file stem); its own row in --reference-subjects, if any, gives bare --match values and is left out of the reference")
      ("align", po::value<std::string>()->default_value("model"), "model: what the model was prepared with (rigid after prepare --align-training procrustes, else none); or none, rigid (Kabsch) or similarity (Umeyama) alignment to the model's mean shape (use what the reference codes were encoded with)")
      ("register", po::bool_switch(), "--scan is a raw scan (any topology, holes, any pose; also STL): register it into the "
       "template's correspondence first, as `ledvae register` does with its defaults; the results also get registered.ply, "
       "fit.ply and the figures scan.png and fit_distance.png; --align is not used")
      ("registration-regions", po::value<std::string>(), "register's regions.csv for a --scan registered earlier: a region "
       "whose registration it marks unreliable (too little of it supported by the scan, or too far from it) is marked so and "
       "never called deviating (with --register the study measures this itself)")
      ("allow-outliers", po::bool_switch(), "profile a scan that looks out of distribution (wrong units, far from every training mesh, codes beyond 10 sd) instead of refusing it");
  add_study_scan_unit_option(o);
  add_mm_per_unit_option(o);
  add_out_option(o, "results/profile");
  add_force_option(o);
  add_threads_option(o, "LibTorch threads (0: all cores)");
  add_device_option(o);
  return o;
}

ProfileOptions profile_options(const po::variables_map& vm, const std::string& command_line) {
  ProfileOptions p;
  p.model_dir = vm["model"].as<std::string>();
  if (vm.count("reference")) p.reference = vm["reference"].as<std::string>();
  if (vm.count("normative")) p.normative = vm["normative"].as<std::string>();
  if (vm.count("age")) p.age = vm["age"].as<double>();
  if (vm.count("covariate"))
    for (const std::string& item : vm["covariate"].as<std::vector<std::string>>()) {
      const size_t eq = item.find('=');
      if (eq == 0 || eq == std::string::npos || eq + 1 == item.size()) throw UsageError("--covariate '" + item + "': expected NAME=VALUE");
      p.covariates[item.substr(0, eq)] = item.substr(eq + 1);
    }
  if (vm.count("reference-subjects")) p.reference_subjects = vm["reference-subjects"].as<std::string>();
  p.match = parse_match(vm["match"].as<std::string>());
  p.scan = vm["scan"].as<std::string>();
  if (vm.count("subject")) p.subject = vm["subject"].as<std::string>();
  p.align = parse_align_option(vm["align"].as<std::string>());
  if (vm["register"].as<bool>()) p.registration = RegisterOptions();
  apply_study_scan_unit_option(vm, p.registration);
  p.mm_per_unit = mm_per_unit_option(vm);
  p.allow_outliers = vm["allow-outliers"].as<bool>();
  if (vm.count("registration-regions")) p.registration_regions = vm["registration-regions"].as<std::string>();
  p.out = vm["out"].as<std::string>();
  p.force = vm["force"].as<bool>();
  set_runtime_options(vm, p);
  p.command_line = command_line;
  return p;
}

int profile_study_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o = profile_option_table();
  po::variables_map vm;
  if (!parse_options("study profile", "--model MODEL_DIR (--reference codes.csv | --normative normative.json --age A [--covariate sex=M]) --scan FILE [...]",
                     "Per region: the Mahalanobis distance of the subject's code from the reference cohort (or, with\n"
                     "--normative, from its norm at the subject's age and covariates), its chi^2(kappa)\n"
                     "percentile (and the exact F-based one for a new draw), per-latent z-scores, flags above the 95th and\n"
                     "99th percentile; the per-vertex displacement of the scan from the decoded reference mean (in mm when\n"
                     "the model knows its unit, else in model units; summary.json says which).",
                     o, args, vm))
    return 0;
  const ProfileOptions p = profile_options(vm, command_line);
  print_profile(run_profile(p));
  return 0;
}

}  // namespace ledvae
