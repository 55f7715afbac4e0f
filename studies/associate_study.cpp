// With one variant per test the canonical correlation is the multiple correlation of the dosage on the
// codes: r^2 = |Q_w' g|^2 / |g|^2 with Q_w an orthonormal basis of the residualised codes and g the
// residualised dosage, so a chunk of variants is one matrix product per region.
#include "studies/associate_study.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/parallel.h"
#include "analysis/io/csv.h"
#include "analysis/io/dosage_table.h"
#include "analysis/stats/association.h"
#include "analysis/stats/f_tests.h"
#include "analysis/stats/multiplicity.h"
#include "studies/study_data.h"

namespace ledvae {

using nlohmann::json;

// ---- summary.json -------------------------------------------------------------------------------

void to_json(json& j, const AssociationHit& h) {
  j = {{"region", h.region}, {"variant", h.variant}, {"canonical_correlation", h.canonical_correlation}, {"p", h.p}, {"q", h.q}};
}

void from_json(const json& j, AssociationHit& h) {
  h.region = j.at("region").get<std::string>();
  h.variant = j.at("variant").get<std::string>();
  h.canonical_correlation = j.at("canonical_correlation").get<double>();
  h.p = j.at("p").get<double>();
  h.q = j.at("q").get<double>();
}

void to_json(json& j, const AssociateSummary& s) {
  j = s.header;
  if (s.header.figures.files.empty() && s.header.figures.skipped.empty()) j.erase("figures");  // renders none
  j["codes"] = s.codes;
  j["genotypes"] = s.genotypes;
  j["subjects_analysed"] = s.subjects_analysed;
  j["covariates"] = s.covariates;
  j["regions"] = s.regions;
  j["variants"] = s.variants;
  j["monomorphic_variants_skipped"] = s.monomorphic_variants_skipped;
  j["missing_dosages_imputed"] = s.missing_dosages_imputed;
  j["tests"] = s.tests;
  j["bonferroni_threshold"] = s.bonferroni_threshold;
  j["significant_bonferroni"] = s.significant_bonferroni;
  j["significant_q_0.05"] = s.significant_q_0_05;
  j["top"] = s.top;
}

void from_json(const json& j, AssociateSummary& s) {
  s.header = j.get<StudyHeader>();
  s.codes = j.at("codes").get<std::string>();
  s.genotypes = j.at("genotypes").get<std::string>();
  s.subjects_analysed = j.at("subjects_analysed").get<long>();
  s.covariates = j.at("covariates").get<std::vector<std::string>>();
  s.regions = j.at("regions").get<std::size_t>();
  s.variants = j.at("variants").get<std::size_t>();
  s.monomorphic_variants_skipped = j.at("monomorphic_variants_skipped").get<long>();
  s.missing_dosages_imputed = j.at("missing_dosages_imputed").get<long long>();
  s.tests = j.at("tests").get<std::size_t>();
  s.bonferroni_threshold = j.at("bonferroni_threshold").get<double>();
  s.significant_bonferroni = j.at("significant_bonferroni").get<long>();
  s.significant_q_0_05 = j.at("significant_q_0.05").get<long>();
  s.top = j.at("top").get<std::vector<AssociationHit>>();
}

// ---- the study ----------------------------------------------------------------------------------

namespace {

// The row of `g` of every subject of `codes`, in the order of `codes`; InputError for duplicates and
// for subjects without genotypes.
std::vector<size_t> genotype_rows(const NumericTable& codes, const DosageTable& g) {
  std::map<std::string, size_t> genotype_row;
  for (size_t r = 0; r < g.subjects.size(); ++r)
    if (!genotype_row.emplace(g.subjects[r], r).second) throw InputError(g.file + ": subject '" + g.subjects[r] + "' appears twice");
  std::vector<size_t> rows;
  std::vector<std::string> missing;
  for (const std::string& id : codes.ids) {
    const auto it = genotype_row.find(id);
    if (it == genotype_row.end()) missing.push_back(id);
    else rows.push_back(it->second);
  }
  if (!missing.empty())
    throw InputError(std::to_string(missing.size()) + " subject(s) of " + codes.file + " have no row in " + g.file + ", e.g. '" + missing.front() + "'");
  return rows;
}

// 1 and the covariates (from the subjects file, matched to the codes' subjects).
CovariateDesign covariate_matrix(const AssociateOptions& o, const NumericTable& codes) {
  const Eigen::Index n = static_cast<Eigen::Index>(codes.ids.size());
  CovariateDesign c{Eigen::MatrixXd::Ones(n, 1), {}};
  if (!o.subjects) return c;
  const CsvTable subjects = read_csv(*o.subjects);
  const std::vector<size_t> rows = match_subjects(subjects, codes.ids, codes.file, true);
  const CovariateDesign d = covariate_design(subjects, rows, o.covariates);
  c.columns.conservativeResize(n, 1 + d.columns.cols());
  c.columns.rightCols(d.columns.cols()) = d.columns;
  c.names = d.names;
  return c;
}

// r^2 per region (rows) and variant (columns), NaN for variants without variation; chunks of variants in parallel.
Eigen::MatrixXd association_r2(const NumericTable& codes, const DosageTable& g, const std::vector<size_t>& g_rows, const Eigen::MatrixXd& C,
                               int chunk, int threads) {
  const Eigen::Index n = static_cast<Eigen::Index>(codes.ids.size());
  std::vector<Eigen::MatrixXd> region_codes;
  std::vector<std::string> region_names;
  for (const Block& b : codes.blocks) {
    Eigen::MatrixXd Y(n, static_cast<Eigen::Index>(b.columns.size()));
    for (size_t k = 0; k < b.columns.size(); ++k) Y.col(static_cast<Eigen::Index>(k)) = codes.values.col(b.columns[k]);
    region_codes.push_back(Y);
    region_names.push_back(codes.file + ", region " + b.name);
  }
  const RegionAssociation association(region_codes, region_names, C);
  const size_t V = g.variants.size();
  Eigen::MatrixXd r2(static_cast<Eigen::Index>(codes.blocks.size()), static_cast<Eigen::Index>(V));
  const size_t chunks = (V + static_cast<size_t>(chunk) - 1) / static_cast<size_t>(chunk);
  ProgressBar progress("association tests", static_cast<long long>(V));
  parallel_for(static_cast<long long>(chunks), threads, [&](long long c) {
    const size_t first = static_cast<size_t>(c) * static_cast<size_t>(chunk), count = std::min<size_t>(static_cast<size_t>(chunk), V - first);
    r2.middleCols(static_cast<Eigen::Index>(first), static_cast<Eigen::Index>(count)) = association.r2(g.columns(g_rows, first, count));
    progress.advance(static_cast<long long>(count));
  });
  progress.finish();
  return r2;
}

struct Tests {
  std::vector<std::pair<size_t, size_t>> tests;  // (region, variant), variant-major
  std::vector<std::array<double, 5>> stats;      // r, wilks, f, df1, df2
  std::vector<double> p_values;
  Eigen::VectorXd q;
  long monomorphic = 0;
};

// Rao's F for one variant (q = 1) equals the exact regression F on (kappa, n - removed - kappa - 1).
Tests rao_tests(const Eigen::MatrixXd& r2, const NumericTable& codes, Eigen::Index n, int removed) {
  Tests t;
  for (Eigen::Index v = 0; v < r2.cols(); ++v) {
    if (std::isnan(r2(0, v))) {
      ++t.monomorphic;
      continue;
    }
    for (size_t b = 0; b < codes.blocks.size(); ++b) {
      const double rr = r2(static_cast<Eigen::Index>(b), v);
      const double p = static_cast<double>(codes.blocks[b].columns.size());
      const double n_eff = static_cast<double>(n - removed);
      const RaoF f = rao_f(1 - rr, p, 1, n_eff - 2);  // error df n - 1 - q with q = 1, as canonical_correlation_tests
      t.tests.emplace_back(b, static_cast<size_t>(v));
      t.p_values.push_back(std::isnan(f.p_value) ? 1.0 : f.p_value);
      t.stats.push_back({std::sqrt(rr), 1 - rr, f.f, f.df1, f.df2});
    }
  }
  return t;
}

void write_results_table(const StudyOutput& out, const Tests& t, const NumericTable& codes, const DosageTable& g) {
  write_file_atomically(out.folder() / "results.csv", [&](std::ostream& f) {
    f << "region,variant,canonical_correlation,wilks,f,df1,df2,p,q\n";
    for (size_t i = 0; i < t.tests.size(); ++i) {
      f << csv_escape(codes.blocks[t.tests[i].first].name) << ',' << csv_escape(g.variants[t.tests[i].second]);
      for (double v : t.stats[i]) f << ',' << format_number(v);
      f << ',' << format_number(t.p_values[i]) << ',' << format_number(t.q[static_cast<Eigen::Index>(i)]) << '\n';
    }
  });
}

std::vector<AssociationHit> strongest(const Tests& t, const NumericTable& codes, const DosageTable& g, size_t how_many) {
  std::vector<size_t> order(t.tests.size());
  std::iota(order.begin(), order.end(), 0);
  const size_t top = std::min(how_many, order.size());
  std::partial_sort(order.begin(), order.begin() + static_cast<long>(top), order.end(),
                    [&](size_t a, size_t b) { return t.p_values[a] < t.p_values[b]; });
  std::vector<AssociationHit> hits;
  for (size_t k = 0; k < top; ++k) {
    const size_t i = order[k];
    hits.push_back({codes.blocks[t.tests[i].first].name, g.variants[t.tests[i].second], t.stats[i][0], t.p_values[i],
                    t.q[static_cast<Eigen::Index>(i)]});
  }
  return hits;
}

AssociateSummary associate_summary(const Tests& t, const NumericTable& codes, const DosageTable& g, const CovariateDesign& c, double alpha) {
  AssociateSummary s;
  s.codes = codes.file;
  s.genotypes = g.file;
  s.subjects_analysed = static_cast<long>(codes.ids.size());
  s.covariates = c.names;
  s.regions = codes.blocks.size();
  s.variants = g.variants.size();
  s.monomorphic_variants_skipped = t.monomorphic;
  s.missing_dosages_imputed = g.missing;
  s.tests = t.tests.size();
  s.bonferroni_threshold = alpha / static_cast<double>(t.tests.size());
  for (size_t i = 0; i < t.tests.size(); ++i) {
    s.significant_bonferroni += t.p_values[i] < s.bonferroni_threshold;
    s.significant_q_0_05 += t.q[static_cast<Eigen::Index>(i)] < 0.05;
  }
  s.top = strongest(t, codes, g, 20);
  return s;
}

int resolved_threads(const AssociateOptions& o) {
  if (!o.covariates.empty() && !o.subjects) throw UsageError("--covariates needs --subjects");
  if (o.chunk < 1) throw UsageError("--chunk must be positive");
  return resolve_threads(o.threads);
}

}  // namespace

AssociateResult run_associate(const AssociateOptions& options, const Progress&) {
  const int threads = resolved_threads(options);
  StudyOutput out(options.out, options.force, "associate", options.command_line);
  const NumericTable codes = read_numeric_table(options.codes, {}, true);
  out.set_code_kind(codes.code_kind);
  require_no_constant_columns(codes);
  const DosageTable g = read_dosage_table(options.genotypes);
  const std::vector<size_t> g_rows = genotype_rows(codes, g);
  const CovariateDesign c = covariate_matrix(options, codes);
  const Eigen::MatrixXd r2 = association_r2(codes, g, g_rows, c.columns, options.chunk, threads);
  Tests t = rao_tests(r2, codes, static_cast<Eigen::Index>(codes.ids.size()), static_cast<int>(c.columns.cols()) - 1);
  if (t.tests.empty()) throw InputError(g.file + ": every variant is monomorphic in the analysed subjects");
  t.q = adjust_p_values(Eigen::Map<const Eigen::VectorXd>(t.p_values.data(), static_cast<Eigen::Index>(t.p_values.size())),
                        Adjustment::BenjaminiHochberg);
  write_results_table(out, t, codes, g);
  AssociateResult result;
  result.summary = associate_summary(t, codes, g, c, options.alpha);
  result.summary.header = out.header();
  out.commit(result.summary);
  result.folder = out.destination();
  return result;
}

}  // namespace ledvae
