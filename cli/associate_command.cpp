// `ledvae study associate`: options onto AssociateOptions, run_associate, a summary on stdout (on MPI
// rank 0 only).
#include <chrono>
#include <cstdio>
#include <iostream>

#include "analysis/core/errors.h"
#include "analysis/core/process_group.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "studies/associate_study.h"

namespace ledvae {

namespace {

void add_associate_options(po::options_description& o) {
  o.add_options()
      ("codes", po::value<std::string>()->required(), "codes CSV (subject column + <region>_<k> columns; ledvae encode)")
      ("genotypes", po::value<std::string>()->required(),
       "PLINK 1 prefix (PREFIX.bed/.bim/.fam; or the .bed), VCF/BCF (.vcf, .vcf.gz, .bcf: DS, else GT), or a dosage CSV "
       "(subject, then one column per variant, 0..2, empty or NA missing). The ALT allele (.bim column 5) is counted")
      ("subjects", po::value<std::string>(), "subjects CSV (a `subject` column) holding the covariates")
      ("covariates", po::value<std::string>()->default_value(""),
       "comma-separated covariate columns of --subjects (numeric as is, others dummy-coded); subjects with a missing value are left out")
      ("missing", po::value<std::string>()->default_value("complete-case"),
       "missing genotype calls: complete-case (per variant, as plink2 --glm; OBS_CT per variant) or mean-imputation")
      ("maf", po::value<double>()->default_value(0.0), "drop variants whose minor allele frequency in the analysed subjects is below this")
      ("geno", po::value<double>()->default_value(1.0), "drop variants whose missing-call rate in the analysed subjects is above this")
      ("chr", po::value<std::string>()->default_value(""), "comma-separated chromosomes to keep (CHROM as in the file)")
      ("extract", po::value<std::string>(), "file of variant IDs to keep (one per line)")
      ("genome-wide", po::value<double>()->default_value(5e-8, "5e-8"), "genome-wide significance threshold (lead table, Manhattan line)")
      ("suggestive", po::value<double>()->default_value(1e-5, "1e-5"), "suggestive threshold (lead table, Manhattan line)")
      ("clump-kb", po::value<double>()->default_value(500.0), "lead variants: one per window of this many kb on a chromosome")
      ("alpha", po::value<double>()->default_value(0.05), "family-wise level of the Bonferroni threshold over regions x variants")
      ("gzip", po::bool_switch(), "write the summary statistics BGZF-compressed (.tsv.gz; gzip and tabix read it)")
      ("block", po::value<int>()->default_value(2000), "variants read and tested at a time (memory grows with it, not with the file)");
  add_out_option(o, "results/associate");
  add_force_option(o);
  add_threads_option(o, "threads (0: all cores); under mpirun, per rank");
}

MissingCalls parse_missing(const std::string& text) {
  if (text == "complete-case") return MissingCalls::CompleteCase;
  if (text == "mean-imputation") return MissingCalls::MeanImputation;
  throw UsageError("--missing must be complete-case or mean-imputation, not '" + text + "'");
}

AssociateOptions associate_options(const po::variables_map& vm, const std::string& command_line) {
  AssociateOptions a;
  a.threads = threads_option(vm);
  a.covariates = parse_name_list(vm["covariates"].as<std::string>());
  a.codes = vm["codes"].as<std::string>();
  a.genotypes = vm["genotypes"].as<std::string>();
  if (vm.count("subjects")) a.subjects = vm["subjects"].as<std::string>();
  a.missing = parse_missing(vm["missing"].as<std::string>());
  a.maf = vm["maf"].as<double>();
  a.geno = vm["geno"].as<double>();
  a.chromosomes = parse_name_list(vm["chr"].as<std::string>());
  if (vm.count("extract")) a.extract = vm["extract"].as<std::string>();
  a.genome_wide = vm["genome-wide"].as<double>();
  a.suggestive = vm["suggestive"].as<double>();
  a.clump_kb = vm["clump-kb"].as<double>();
  a.alpha = vm["alpha"].as<double>();
  a.gzip = vm["gzip"].as<bool>();
  a.block = vm["block"].as<int>();
  a.out = vm["out"].as<std::string>();
  a.force = vm["force"].as<bool>();
  a.command_line = command_line;
  return a;
}

void print_associate(const AssociateResult& r, double seconds) {
  const AssociateSummary& s = r.summary;
  const VariantCounts& v = s.variants;
  std::printf("%zu regions x %lld variants tested (%lld read; %lld monomorphic, %lld filtered), %ld subjects, %d process(es): "
              "%lld tests in %.1fs (%.0f variants/s)\n",
              s.regions, v.tested, v.read, v.monomorphic,
              v.filtered_chromosome + v.filtered_extract + v.filtered_maf + v.filtered_missing_rate + v.untestable, s.join.analysed,
              s.processes, s.tests, seconds, seconds > 0 ? static_cast<double>(v.read) / seconds : 0.0);
  std::printf("Bonferroni threshold %.3g: %lld significant region tests\n", s.bonferroni_threshold, s.significant_bonferroni);
  for (const GwasTestSummary& t : s.per_test)
    std::printf("  %-14s lambda_GC %.3f, p < 0.05 in %.4f, genome-wide hits %lld, leads %ld\n", t.test.c_str(), t.lambda_gc,
                t.share_p_below_0_05, t.genome_wide_hits, t.leads);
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
  if (!parse_options("study associate", "--codes codes.csv --genotypes PREFIX|file.vcf.gz|G.csv [--subjects S.csv --covariates age,sex] [--out DIR]",
                     "A GWAS per region: for each variant and region, the canonical correlation of the region's codes with\n"
                     "the ALT dosage after regressing the covariates out of both, Wilks' Lambda and its exact F (df1 = the\n"
                     "region's latents, df2 = OBS_CT - covariate columns - df1), and an omnibus test of all latents at once.\n"
                     "Genotypes are streamed in blocks, so memory does not grow with the number of variants. Subjects join\n"
                     "by IID (or FID_IID); the counts kept and left out at each join are printed and recorded. Writes\n"
                     "sumstats/<region>.tsv[.gz] and sumstats/omnibus.tsv[.gz] (#CHROM POS ID REF ALT A1 A1_FREQ OBS_CT\n"
                     "CANCOR F_STAT DF1 DF2 P LOG10_P, LOG10_P = -log10 P), regions.csv (lambda_GC, share of p < 0.05,\n"
                     "hits), leads.tsv (clumped by distance below --suggestive), manhattan.png and qq.png with a display,\n"
                     "and summary.json. Distributed: `mpirun -n R ledvae study associate ...` shares the blocks among the\n"
                     "ranks; rank 0 writes the same files a single process writes.",
                     o, args, vm))
    return 0;
  const auto start = std::chrono::steady_clock::now();
  const bool rank0 = !launched_by_mpirun() || ProcessGroup::world().rank() == 0;
  const AssociateResult result = run_associate(associate_options(vm, command_line), Progress(rank0));
  if (rank0) print_associate(result, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return 0;
}

}  // namespace ledvae
