#include "studies/associate_study.h"
#include "analysis/core/interruption.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/parallel.h"
#include "analysis/core/process_group.h"
#include "analysis/io/csv.h"
#include "analysis/io/genotype_source.h"
#include "analysis/io/sumstats.h"
#include "analysis/stats/gwas_summary.h"
#include "studies/association_block.h"
#include "studies/association_inputs.h"
#include "studies/gwas_figures.h"
#include "studies/study_data.h"

namespace ledvae {

using nlohmann::json;
namespace fs = std::filesystem;

// ---- the study ----------------------------------------------------------------------------------

namespace {

void check_options(const AssociateOptions& o) {
  if (!o.covariates.empty() && !o.subjects) throw UsageError("--covariates needs --subjects");
  if (o.block < 1) throw UsageError("--block must be at least 1 variant");
  if (!(o.maf >= 0 && o.maf <= 0.5)) throw UsageError("--maf must be in [0, 0.5]");
  if (!(o.geno >= 0 && o.geno <= 1)) throw UsageError("--geno must be in [0, 1]");
  if (!(o.genome_wide > 0 && o.genome_wide < 1) || !(o.suggestive > 0 && o.suggestive < 1) || o.suggestive < o.genome_wide)
    throw UsageError("--genome-wide and --suggestive must be in (0, 1), the suggestive threshold not below the genome-wide one");
  if (!(o.clump_kb >= 0)) throw UsageError("--clump-kb must be non-negative");
  if (!(o.alpha > 0 && o.alpha < 1)) throw UsageError("--alpha must be in (0, 1)");
}

// ---- testing a block ----
struct Study {
  const AssociateOptions& o;
  const RegionGwas& gwas;
  const std::vector<std::string>& test_names;  // regions, then "omnibus"
  const std::vector<size_t>& sample_rows;
  int threads;
};

void append_line(std::string& out, const VariantInfo& v, double frequency, int observed, double r2, double f, double df1, double df2,
                 double minus_log10_p) {
  char numbers[256];
  std::snprintf(numbers, sizeof numbers, "\t%.6g\t%d\t%.8g\t%.8g\t%.0f\t%.0f\t", frequency, observed, std::sqrt(r2), f, df1, df2);
  out += v.chrom;
  out += '\t';
  out += std::to_string(v.pos);
  out += '\t';
  out += v.id;
  out += '\t';
  out += v.ref;
  out += '\t';
  out += v.alt;
  out += '\t';
  out += v.alt;  // A1: the counted allele
  out += numbers;
  out += format_p_value(minus_log10_p);
  char log_p[32];
  std::snprintf(log_p, sizeof log_p, "\t%.8g\n", minus_log10_p);
  out += log_p;
}

// Tests variants [first, first + count) of `kept` (columns of `dosages`) into `out` (lines in order).
BlockOutput test_slice(const Study& s, const GenotypeBlock& block, long long block_start, const std::vector<Eigen::Index>& kept, size_t first,
                       size_t count) {
  const int tests = static_cast<int>(s.test_names.size()), regions = tests - 1;
  BlockOutput out;
  out.text.assign(static_cast<size_t>(tests), std::string());
  out.minus_log10_p.assign(static_cast<size_t>(tests), {});
  const Eigen::Index n = static_cast<Eigen::Index>(s.sample_rows.size());
  Eigen::MatrixXf x(n, static_cast<Eigen::Index>(count));
  for (size_t k = 0; k < count; ++k)
    for (Eigen::Index i = 0; i < n; ++i)
      x(i, static_cast<Eigen::Index>(k)) = block.dosages(static_cast<Eigen::Index>(s.sample_rows[static_cast<size_t>(i)]), kept[first + k]);
  // --geno and --maf on the analysed subjects, before testing.
  std::vector<Eigen::Index> pass;
  for (Eigen::Index k = 0; k < x.cols(); ++k) {
    double sum = 0;
    long present = 0;
    for (Eigen::Index i = 0; i < n; ++i)
      if (!std::isnan(x(i, k))) {
        sum += x(i, k);
        ++present;
      }
    const double missing_rate = 1 - static_cast<double>(present) / static_cast<double>(n);
    const double freq = present ? sum / (2.0 * static_cast<double>(present)) : 0.0;
    if (missing_rate > s.o.geno) {
      ++out.counts.filtered_missing_rate;
    } else if (s.o.maf > 0 && std::min(freq, 1 - freq) < s.o.maf) {
      ++out.counts.filtered_maf;
    } else {
      pass.push_back(k);
    }
  }
  Eigen::MatrixXf tested(n, static_cast<Eigen::Index>(pass.size()));
  for (size_t j = 0; j < pass.size(); ++j) tested.col(static_cast<Eigen::Index>(j)) = x.col(pass[j]);
  const BlockTests t = s.gwas.test(tested, s.o.missing);
  const double suggestive = -std::log10(s.o.suggestive);
  for (size_t j = 0; j < pass.size(); ++j) {
    const Eigen::Index v = static_cast<Eigen::Index>(j);
    const VariantInfo& info = block.variants[static_cast<size_t>(kept[first + static_cast<size_t>(pass[j])])];
    if (!t.tested[j]) {
      if (t.observed[v] > 0 && !std::isnan(t.alt_frequency[v]) && (t.alt_frequency[v] == 0 || t.alt_frequency[v] == 1)) ++out.counts.monomorphic;
      else ++out.counts.untestable;
      continue;
    }
    ++out.counts.tested;
    for (int test = 0; test < tests; ++test) {
      const double lp = t.minus_log10_p(test, v);
      append_line(out.text[static_cast<size_t>(test)], info, t.alt_frequency[v], t.observed[v], t.r2(test, v), t.f(test, v), t.df1(test, v),
                  t.df2(test, v), lp);
      out.minus_log10_p[static_cast<size_t>(test)].push_back(lp);
      const BlockHit hit{test, {info.chrom, info.id, info.pos, lp, std::sqrt(t.r2(test, v))}};
      if (lp >= suggestive) out.hits.push_back(hit);
      if (test < regions) out.strongest.push_back(hit);
      const long long index = block_start + kept[first + static_cast<size_t>(pass[j])];
      if (test == regions && (lp >= 2 || index % 10 == 0))  // the figure's points, thinned below p = 0.01
        out.omnibus_points.push_back({info.chrom, info.pos, lp});
    }
  }
  return out;
}

void keep_strongest(std::vector<BlockHit>& hits, size_t how_many) {
  const auto stronger = [](const BlockHit& a, const BlockHit& b) { return a.a.minus_log10_p > b.a.minus_log10_p; };
  if (hits.size() > how_many) {
    std::nth_element(hits.begin(), hits.begin() + static_cast<long>(how_many), hits.end(), stronger);
    hits.resize(how_many);
  }
  std::stable_sort(hits.begin(), hits.end(), stronger);
}

void add_counts(VariantCounts& a, const VariantCounts& b) {
  a.tested += b.tested;
  a.monomorphic += b.monomorphic;
  a.untestable += b.untestable;
  a.filtered_maf += b.filtered_maf;
  a.filtered_missing_rate += b.filtered_missing_rate;
}

// One block: the site filters, then slices of the kept variants on the threads, joined in order.
BlockOutput compute_block(const Study& s, const SiteFilter& filter, const GenotypeBlock& block, long long block_start) {
  std::vector<Eigen::Index> kept;
  VariantCounts site;
  for (size_t v = 0; v < block.variants.size(); ++v) {
    const VariantInfo& info = block.variants[v];
    if (!filter.chromosomes.empty() && !filter.chromosomes.count(info.chrom)) ++site.filtered_chromosome;
    else if (filter.by_id && !filter.ids.count(info.id)) ++site.filtered_extract;
    else kept.push_back(static_cast<Eigen::Index>(v));
  }
  const size_t slices = std::max<size_t>(1, std::min<size_t>(static_cast<size_t>(s.threads), (kept.size() + 63) / 64));
  std::vector<BlockOutput> parts(slices);
  parallel_for(static_cast<long long>(slices), s.threads, [&](long long p) {
    const size_t first = kept.size() * static_cast<size_t>(p) / slices, last = kept.size() * static_cast<size_t>(p + 1) / slices;
    parts[static_cast<size_t>(p)] = test_slice(s, block, block_start, kept, first, last - first);
  });
  BlockOutput out = std::move(parts[0]);
  for (size_t p = 1; p < slices; ++p) {
    for (size_t t = 0; t < out.text.size(); ++t) {
      out.text[t] += parts[p].text[t];
      out.minus_log10_p[t].insert(out.minus_log10_p[t].end(), parts[p].minus_log10_p[t].begin(), parts[p].minus_log10_p[t].end());
    }
    out.hits.insert(out.hits.end(), parts[p].hits.begin(), parts[p].hits.end());
    out.strongest.insert(out.strongest.end(), parts[p].strongest.begin(), parts[p].strongest.end());
    out.omnibus_points.insert(out.omnibus_points.end(), parts[p].omnibus_points.begin(), parts[p].omnibus_points.end());
    add_counts(out.counts, parts[p].counts);
  }
  out.counts.read = static_cast<long long>(block.variants.size());
  out.counts.filtered_chromosome = site.filtered_chromosome;
  out.counts.filtered_extract = site.filtered_extract;
  keep_strongest(out.strongest, 20);
  return out;
}

// ---- what process 0 gathers ----
struct Gathered {
  std::vector<std::unique_ptr<SumstatsWriter>> writers;
  std::vector<InflationAccumulator> inflation;
  std::vector<long long> genome_wide_hits, suggestive_hits;
  std::vector<BlockHit> hits, strongest;
  std::vector<ManhattanPoint> omnibus_points;
  VariantCounts counts;
  std::vector<double> strong_region_tests;  // -log10 p of every region test below alpha / regions (Bonferroni candidates)
};

// The Bonferroni threshold alpha / tests is at most alpha / regions: the region tests below that are kept.
void absorb(Gathered& g, BlockOutput&& b, double genome_wide, double bonferroni_candidate) {
  const size_t regions = b.text.size() - 1;
  for (size_t t = 0; t < b.text.size(); ++t) {
    g.writers[t]->write(b.text[t]);
    for (double lp : b.minus_log10_p[t]) {
      g.inflation[t].add(lp);
      if (lp >= genome_wide) ++g.genome_wide_hits[t];
      if (t < regions && lp >= bonferroni_candidate) g.strong_region_tests.push_back(lp);
    }
  }
  for (const BlockHit& h : b.hits) ++g.suggestive_hits[static_cast<size_t>(h.test)];
  g.hits.insert(g.hits.end(), b.hits.begin(), b.hits.end());
  g.strongest.insert(g.strongest.end(), b.strongest.begin(), b.strongest.end());
  keep_strongest(g.strongest, 20);
  g.omnibus_points.insert(g.omnibus_points.end(), b.omnibus_points.begin(), b.omnibus_points.end());
  g.counts.read += b.counts.read;
  g.counts.filtered_chromosome += b.counts.filtered_chromosome;
  g.counts.filtered_extract += b.counts.filtered_extract;
  add_counts(g.counts, b.counts);
}

std::string safe_file_stem(const std::string& name) {
  std::string s = name;
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-') c = '_';
  return s;
}

// The stream: every process reads every block; block b is tested by process b mod P and gathered, in
// block order, by process 0.
void read_and_test(const Study& s, GenotypeSource& source, const ProcessGroup& group, Gathered* gathered) {
  const double bonferroni_candidate = -std::log10(s.o.alpha / static_cast<double>(s.test_names.size() - 1));
  const SiteFilter filter = site_filter(s.o);
  const double genome_wide = -std::log10(s.o.genome_wide);
  GenotypeBlock block;
  long long index = 0, start = 0;
  std::unique_ptr<ProgressBar> bar;
  if (group.rank() == 0) bar = std::make_unique<ProgressBar>("variants", -1);
  while (source.next_block(static_cast<size_t>(s.o.block), block)) {
    const std::string if_stopped = "after " + std::to_string(start) + " variants; no summary statistics were kept";
    throw_if_interrupted(if_stopped);
    const int owner = static_cast<int>(index % group.size());
    if (owner == group.rank()) {
      BlockOutput out = compute_block(s, filter, block, start);
      if (group.rank() == 0) absorb(*gathered, std::move(out), genome_wide, bonferroni_candidate);
      else group.send(0, serialise_block(out), ", " + if_stopped);
    } else if (group.rank() == 0) {
      absorb(*gathered, deserialise_block(group.receive(owner, ", " + if_stopped)), genome_wide, bonferroni_candidate);
    }
    if (bar) bar->advance(static_cast<long long>(block.variants.size()));
    ++index;
    start += static_cast<long long>(block.variants.size());
  }
  if (bar) bar->finish();
  if (gathered) gathered->counts.multiallelic_skipped = source.skipped_multiallelic();
}

void write_leads(const StudyOutput& out, const std::vector<LeadVariant>& leads) {
  write_file_atomically(out.folder() / "leads.tsv", [&](std::ostream& f) {
    f << "TEST\t#CHROM\tPOS\tID\tP\tLOG10_P\tCANCOR\tCLUMP_SIZE\tGENOME_WIDE\n";
    for (const LeadVariant& l : leads) {
      char numbers[96];
      std::snprintf(numbers, sizeof numbers, "%.6g\t%.6g", l.minus_log10_p, l.canonical_correlation);
      f << l.test << '\t' << l.chrom << '\t' << l.pos << '\t' << l.id << '\t' << format_p_value(l.minus_log10_p) << '\t' << numbers << '\t'
        << l.clump_size << '\t' << (l.genome_wide ? "yes" : "no") << '\n';
    }
  });
}

void write_regions_table(const StudyOutput& out, const std::vector<GwasTestSummary>& per_test) {
  std::vector<std::vector<std::string>> rows;
  for (const GwasTestSummary& t : per_test)
    rows.push_back({t.test, std::to_string(t.df1), t.file, std::to_string(t.tests), format_number(t.lambda_gc), format_number(t.share_p_below_0_05),
                    std::to_string(t.genome_wide_hits), std::to_string(t.suggestive_hits), std::to_string(t.leads)});
  out.write_csv("regions.csv", {"test", "df1", "file", "tests", "lambda_gc", "share_p_below_0.05", "genome_wide_hits", "suggestive_hits", "leads"},
                rows);
}

// Summaries, leads, tables and figures from what process 0 gathered.
AssociateSummary finish(StudyOutput& out, const AssociateOptions& o, const std::vector<std::string>& names, const RegionGwas& gwas,
                        Gathered& g) {
  AssociateSummary s;
  s.genome_wide = o.genome_wide;
  s.suggestive = o.suggestive;
  s.clump_kb = o.clump_kb;
  s.variants = g.counts;
  s.regions = names.size() - 1;
  s.tests = g.counts.tested * static_cast<long long>(s.regions);
  s.bonferroni_threshold = o.alpha / static_cast<double>(s.tests);
  const double bonferroni = -std::log10(s.bonferroni_threshold);
  s.significant_bonferroni = std::count_if(g.strong_region_tests.begin(), g.strong_region_tests.end(), [&](double lp) { return lp >= bonferroni; });
  const double genome_wide = -std::log10(o.genome_wide);
  for (size_t t = 0; t < names.size(); ++t) {
    g.writers[t]->close();
    GwasTestSummary ts;
    ts.test = names[t];
    ts.df1 = t + 1 < names.size() ? gwas.kappa(static_cast<int>(t)) : gwas.latents();
    ts.file = "sumstats/" + safe_file_stem(names[t]) + (o.gzip ? ".tsv.gz" : ".tsv");
    ts.tests = g.inflation[t].count();
    ts.lambda_gc = g.inflation[t].lambda_gc();
    ts.share_p_below_0_05 = g.inflation[t].share_below_0_05();
    ts.genome_wide_hits = g.genome_wide_hits[t];
    ts.suggestive_hits = g.suggestive_hits[t];
    std::vector<Association> hits;
    for (const BlockHit& h : g.hits)
      if (static_cast<size_t>(h.test) == t) hits.push_back(h.a);
    for (const Lead& lead : clump_by_distance(hits, static_cast<long long>(std::llround(o.clump_kb * 1000)))) {
      s.leads.push_back({names[t], lead.variant.chrom, lead.variant.id, lead.variant.pos, std::pow(10.0, -lead.variant.minus_log10_p),
                         lead.variant.minus_log10_p, lead.variant.canonical_correlation, lead.clump_size, lead.variant.minus_log10_p >= genome_wide});
      ++ts.leads;
    }
    s.per_test.push_back(ts);
  }
  std::stable_sort(s.leads.begin(), s.leads.end(), [](const LeadVariant& a, const LeadVariant& b) { return a.minus_log10_p > b.minus_log10_p; });
  for (const BlockHit& h : g.strongest)
    s.top.push_back({names[static_cast<size_t>(h.test)], h.a.id, h.a.canonical_correlation, std::pow(10.0, -h.a.minus_log10_p)});
  write_leads(out, s.leads);
  write_regions_table(out, s.per_test);
  if (out.figures_possible() && g.counts.tested > 0) {
    render_manhattan_png(g.omnibus_points, o.genome_wide, o.suggestive, "omnibus test of all latents", out.folder() / "manhattan.png");
    out.add_figure("manhattan.png");
    std::vector<QqSeries> qq;
    for (size_t t = 0; t < names.size(); ++t) qq.push_back({names[t], g.inflation[t].lambda_gc(), g.inflation[t].qq_points()});
    render_gwas_qq_png(qq, out.folder() / "qq.png");
    out.add_figure("qq.png");
  }
  return s;
}

std::vector<Eigen::MatrixXd> region_codes(const NumericTable& codes, const std::vector<size_t>& rows) {
  std::vector<Eigen::MatrixXd> out;
  for (const Block& b : codes.blocks) {
    Eigen::MatrixXd y(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(b.columns.size()));
    for (size_t i = 0; i < rows.size(); ++i)
      for (size_t k = 0; k < b.columns.size(); ++k)
        y(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = codes.values(static_cast<Eigen::Index>(rows[i]), b.columns[k]);
    out.push_back(y);
  }
  return out;
}

}  // namespace

AssociateResult run_associate(const AssociateOptions& o, const Progress& progress) {
  check_options(o);
  const int threads = resolve_threads(o.threads);
  const ProcessGroup& group = ProcessGroup::world();
  std::unique_ptr<StudyOutput> out;
  if (group.rank() == 0) out = std::make_unique<StudyOutput>(o.out, o.force, StudyKind::Associate, o.command_line);
  const NumericTable codes = read_numeric_table(o.codes, {}, true);
  require_no_constant_columns(codes);
  std::unique_ptr<GenotypeSource> source = open_genotypes(o.genotypes);
  const GeneticSubjects subjects = join_subjects(o, codes, *source);
  const JoinCounts& n = subjects.counts;
  if (group.rank() == 0)
    progress.step(std::to_string(n.analysed) + " subjects analysed: " + std::to_string(n.code_subjects) + " with codes, " +
                  std::to_string(n.genotype_samples) + " genotyped (matched on " + n.matched_on + "); left out: " +
                  std::to_string(n.codes_without_genotypes) + " without genotypes, " + std::to_string(n.without_covariates) +
                  " without covariates; " + std::to_string(n.genotypes_without_codes) + " genotyped samples have no codes");
  std::vector<std::string> names;
  for (const Block& b : codes.blocks) names.push_back(b.name);
  const RegionGwas gwas(region_codes(codes, subjects.code_rows), names, subjects.covariates);
  const int minimum = gwas.covariate_columns() + gwas.latents() + 2;
  if (n.analysed < minimum)
    throw InputError(std::to_string(n.analysed) + " subjects join " + codes.file + ", " + source->file() +
                     (o.subjects ? " and " + o.subjects->string() : std::string()) + ": the omnibus test of " + std::to_string(gwas.latents()) +
                     " latents with " + std::to_string(gwas.covariate_columns()) + " covariate columns needs at least " + std::to_string(minimum));
  names.push_back("omnibus");
  std::unique_ptr<Gathered> gathered;
  if (group.rank() == 0) {
    out->set_code_kind(codes.code_kind);
    fs::create_directories(out->folder() / "sumstats");
    gathered = std::make_unique<Gathered>();
    for (const std::string& name : names)
      gathered->writers.push_back(
          std::make_unique<SumstatsWriter>(out->folder() / "sumstats" / (safe_file_stem(name) + (o.gzip ? ".tsv.gz" : ".tsv")), o.gzip));
    gathered->inflation.resize(names.size());
    gathered->genome_wide_hits.assign(names.size(), 0);
    gathered->suggestive_hits.assign(names.size(), 0);
  }
  const Study study{o, gwas, names, subjects.sample_rows, threads};
  read_and_test(study, *source, group, gathered.get());
  AssociateResult result;
  if (group.rank() != 0) return result;
  if (gathered->counts.tested == 0)
    throw InputError(source->file() + ": no variant left to test (" + std::to_string(gathered->counts.read) + " read; monomorphic " +
                     std::to_string(gathered->counts.monomorphic) + ", filtered " +
                     std::to_string(gathered->counts.filtered_maf + gathered->counts.filtered_missing_rate +
                                    gathered->counts.filtered_chromosome + gathered->counts.filtered_extract) + ")");
  AssociateSummary s = finish(*out, o, names, gwas, *gathered);
  s.codes = codes.file;
  s.genotypes = source->file();
  s.genotype_format = source->format();
  s.missing_calls = missing_calls_name(o.missing);
  s.processes = group.size();
  s.join = n;
  s.covariates = subjects.covariate_names;
  s.header = out->header();
  result.summary = s;
  out->commit(s);
  result.folder = out->destination();
  return result;
}

}  // namespace ledvae
