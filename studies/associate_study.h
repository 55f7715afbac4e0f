// `study associate`: a per-region GWAS. Genotypes (PLINK .bed/.bim/.fam, VCF/BCF, or a dosage CSV) are
// streamed in blocks of variants; per region and variant, the canonical correlation of the region's codes
// with the ALT dosage after regressing the covariates out of both, Wilks' Lambda and its exact Rao F
// (analysis/stats/region_gwas.h), and an omnibus test of all latents at once. Output: one summary-
// statistics file per region and one for the omnibus (sumstats/<region>.tsv[.gz], plink2's columns),
// regions.csv (lambda_GC, the share of p < 0.05, hits), leads.tsv (clumped by distance), a Manhattan and
// a QQ plot (with a display) and summary.json. Under mpirun the blocks are shared round-robin by the
// ranks and rank 0 writes everything, byte for byte what one process writes.
#pragma once
#include <cstddef>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "analysis/core/progress.h"
#include "analysis/stats/region_gwas.h"
#include "studies/study_output.h"

namespace ledvae {

struct AssociateOptions {
  std::filesystem::path codes;      // codes CSV: subject column + <region>_<k> columns
  std::filesystem::path genotypes;  // PLINK prefix (or .bed), .vcf/.vcf.gz/.bcf, or a dosage CSV
  std::optional<std::filesystem::path> subjects;  // subjects CSV holding the covariates
  std::vector<std::string> covariates;  // columns of `subjects` (numeric as is, others dummy-coded); need `subjects`
  MissingCalls missing = MissingCalls::CompleteCase;
  double maf = 0;                   // drop variants whose minor allele frequency (analysed subjects) is below
  double geno = 1;                  // drop variants whose missing-call rate (analysed subjects) is above
  std::vector<std::string> chromosomes;          // keep only these CHROM values (empty: all)
  std::optional<std::filesystem::path> extract;  // keep only the variant IDs listed (one per line)
  double genome_wide = 5e-8, suggestive = 1e-5;  // thresholds of the lead table and the figures
  double clump_kb = 500;            // leads: one per window of this many kb
  double alpha = 0.05;              // family-wise level of the Bonferroni threshold over every test
  bool gzip = false;                // BGZF-compressed summary statistics (.tsv.gz)
  int block = 2000;                 // variants per block
  std::filesystem::path out = "results/associate";
  bool force = false;  // replace `out` if it exists
  int threads = 0;     // 0: all cores (per MPI rank)
  std::string command_line;  // provenance, into summary.json
};

// How the subjects of the three inputs met (printed and in summary.json "join").
struct JoinCounts {
  long genotype_samples = 0, code_subjects = 0, analysed = 0;
  long codes_without_genotypes = 0, genotypes_without_codes = 0, without_covariates = 0;
  std::string matched_on;  // "IID", "FID_IID" or "IID and FID_IID"
};

struct VariantCounts {
  long long read = 0, tested = 0, monomorphic = 0, untestable = 0;
  long long filtered_chromosome = 0, filtered_extract = 0, filtered_maf = 0, filtered_missing_rate = 0, multiallelic_skipped = 0;
};

// One test's file and calibration (the regions, then "omnibus").
struct GwasTestSummary {
  std::string test;
  int df1 = 0;  // the latents tested
  std::string file;
  long long tests = 0, genome_wide_hits = 0, suggestive_hits = 0;
  double lambda_gc = 0, share_p_below_0_05 = 0;
  long leads = 0;
};

struct LeadVariant {
  std::string test, chrom, id;
  long long pos = 0;
  double p = 1, minus_log10_p = 0, canonical_correlation = 0;
  int clump_size = 1;
  bool genome_wide = false;
};

// summary.json "top": the strongest tests by p.
struct AssociationHit {
  std::string region, variant;
  double canonical_correlation = 0, p = 1;
};

struct AssociateSummary {
  StudyHeader header;
  std::string codes, genotypes, genotype_format, missing_calls;
  int processes = 1;  // MPI ranks
  JoinCounts join;
  std::vector<std::string> covariates;  // the design's column names (dummy levels as name=level)
  VariantCounts variants;
  std::size_t regions = 0;
  long long tests = 0;  // regions x tested variants (the omnibus not counted)
  double bonferroni_threshold = 0;  // alpha / tests
  long long significant_bonferroni = 0;
  double genome_wide = 5e-8, suggestive = 1e-5, clump_kb = 500;
  std::vector<GwasTestSummary> per_test;  // the regions in model order, then the omnibus
  std::vector<LeadVariant> leads;         // every test's clumped leads below `suggestive`, strongest first
  std::vector<AssociationHit> top;        // up to 20 region tests, by increasing p
};
void to_json(nlohmann::json& j, const JoinCounts& c); void from_json(const nlohmann::json& j, JoinCounts& c);
void to_json(nlohmann::json& j, const VariantCounts& v); void from_json(const nlohmann::json& j, VariantCounts& v);
void to_json(nlohmann::json& j, const GwasTestSummary& t); void from_json(const nlohmann::json& j, GwasTestSummary& t);
void to_json(nlohmann::json& j, const LeadVariant& l); void from_json(const nlohmann::json& j, LeadVariant& l);
void to_json(nlohmann::json& j, const AssociationHit& h); void from_json(const nlohmann::json& j, AssociationHit& h);
void to_json(nlohmann::json& j, const AssociateSummary& s); void from_json(const nlohmann::json& j, AssociateSummary& s);

using AssociateResult = StudyResult<AssociateSummary>;  // folder: empty on MPI ranks other than 0

// UsageError for bad options, InputError for bad data (nothing written then; under mpirun the caller
// aborts every rank).
AssociateResult run_associate(const AssociateOptions& options, const Progress& progress);

}  // namespace ledvae
