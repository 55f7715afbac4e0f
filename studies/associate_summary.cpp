// summary.json of `study associate`: its fields to and from JSON (NaN written as null).
#include <nlohmann/json.hpp>

#include "studies/associate_study.h"
#include "studies/json_fields.h"

namespace ledvae {

using nlohmann::json;

namespace {

template <class F> void fields(AssociationHit& h, const F& f) {
  f("region", h.region), f("variant", h.variant), f("canonical_correlation", h.canonical_correlation), f("p", h.p);
}

template <class F> void fields(JoinCounts& c, const F& f) {
  f("genotype_samples", c.genotype_samples), f("code_subjects", c.code_subjects), f("analysed", c.analysed),
      f("codes_without_genotypes", c.codes_without_genotypes), f("genotypes_without_codes", c.genotypes_without_codes),
      f("without_covariates", c.without_covariates), f("matched_on", c.matched_on);
}

template <class F> void fields(VariantCounts& v, const F& f) {
  f("read", v.read), f("tested", v.tested), f("monomorphic", v.monomorphic), f("untestable", v.untestable),
      f("filtered_chromosome", v.filtered_chromosome), f("filtered_extract", v.filtered_extract), f("filtered_maf", v.filtered_maf),
      f("filtered_missing_rate", v.filtered_missing_rate), f("multiallelic_skipped", v.multiallelic_skipped);
}

template <class F> void fields(GwasTestSummary& t, const F& f) {
  f("test", t.test), f("df1", t.df1), f("file", t.file), f("tests", t.tests), f("lambda_gc", t.lambda_gc),
      f("share_p_below_0.05", t.share_p_below_0_05), f("genome_wide_hits", t.genome_wide_hits), f("suggestive_hits", t.suggestive_hits),
      f("leads", t.leads);
}

template <class F> void fields(LeadVariant& l, const F& f) {
  f("test", l.test), f("chrom", l.chrom), f("pos", l.pos), f("id", l.id), f("p", l.p), f("minus_log10_p", l.minus_log10_p),
      f("canonical_correlation", l.canonical_correlation), f("clump_size", l.clump_size), f("genome_wide", l.genome_wide);
}

template <class F> void fields(AssociateSummary& s, const F& f) {
  f("codes", s.codes), f("genotypes", s.genotypes), f("genotype_format", s.genotype_format), f("missing_calls", s.missing_calls),
      f("processes", s.processes), f("join", s.join), f("covariates", s.covariates), f("variants", s.variants),
      f("regions", s.regions), f("tests", s.tests), f("bonferroni_threshold", s.bonferroni_threshold),
      f("significant_bonferroni", s.significant_bonferroni), f("genome_wide", s.genome_wide), f("suggestive", s.suggestive),
      f("clump_kb", s.clump_kb), f("per_test", s.per_test), f("leads", s.leads), f("top", s.top);
}

}  // namespace

LEDVAE_JSON_FROM_FIELDS(JoinCounts)
LEDVAE_JSON_FROM_FIELDS(VariantCounts)
LEDVAE_JSON_FROM_FIELDS(GwasTestSummary)
LEDVAE_JSON_FROM_FIELDS(LeadVariant)
LEDVAE_JSON_FROM_FIELDS(AssociationHit)

void to_json(json& j, const AssociateSummary& s) {
  j = s.header;
  fields(for_writing(s), JsonWriter{j});
}

void from_json(const json& j, AssociateSummary& s) {
  s = AssociateSummary();
  s.header = j.get<StudyHeader>();
  fields(s, JsonReader{j});
}

}  // namespace ledvae
