// `study associate`: per region x variant, the canonical correlation between the region's codes and
// the variant's dosage after regressing the covariates out of both, with Wilks' Lambda and Rao's F.
// With one variant per test the canonical correlation is the multiple correlation of the dosage on the
// codes: r^2 = |Q_w' g|^2 / |g|^2 with Q_w an orthonormal basis of the residualised codes and g the
// residualised dosage, so a chunk of variants is one matrix product per region.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <numeric>

#include "analysis/csv.h"
#include "analysis/dosage_table.h"
#include "analysis/errors.h"
#include "analysis/files.h"
#include "analysis/model_directory.h"
#include "analysis/parallel.h"
#include "analysis/progress.h"
#include "analysis/stats/association.h"
#include "analysis/stats/f_tests.h"
#include "analysis/stats/multiplicity.h"
#include "studies/options.h"
#include "studies/studies.h"
#include "studies/study_data.h"

namespace ledvae {

namespace fs = std::filesystem;


int associate_study(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  o.add_options()
      ("codes", po::value<std::string>()->required(), "codes CSV (subject column + <region>_<k> columns)")
      ("genotypes", po::value<std::string>()->required(), "dosage CSV: subject, then one column per variant (0..2; empty or NA = missing, mean-imputed)")
      ("subjects", po::value<std::string>(), "subjects CSV holding the covariates")
      ("covariates", po::value<std::string>()->default_value(""), "comma-separated covariate columns of --subjects (numeric as is, others dummy-coded)")
      ("alpha", po::value<double>()->default_value(0.05), "family-wise level of the Bonferroni threshold over regions x variants")
      ("out", po::value<std::string>()->default_value("results/associate"), "results folder")
      ("force", po::bool_switch(), "replace --out if it exists")
      ("chunk", po::value<int>()->default_value(4096), "variants per block of the vectorised computation")
      ("threads", po::value<int>()->default_value(0), "worker threads (0: all cores)");
  po::variables_map vm;
  if (!parse_options("study associate", "--codes codes.csv --genotypes G.csv [--subjects S.csv --covariates age,sex] [--out DIR]",
                     "Per region and variant: canonical correlation of the codes with the dosage (covariates regressed out of\n"
                     "both), Wilks' Lambda, Rao's F and p; q-values (BH) across all tests and the Bonferroni threshold for\n"
                     "regions x variants. Subjects are those of --codes; every one needs a genotype row.",
                     o, args, vm))
    return 0;
  const auto start = std::chrono::steady_clock::now();
  const int threads = threads_option(vm);
  const std::vector<std::string> covariates = split_list(vm["covariates"].as<std::string>());
  if (!covariates.empty() && !vm.count("subjects")) throw UsageError("--covariates needs --subjects");
  const int chunk = vm["chunk"].as<int>();
  if (chunk < 1) throw UsageError("--chunk must be positive");
  StagedDirectory out(vm["out"].as<std::string>(), vm["force"].as<bool>());

  const NumericTable codes = read_numeric_table(vm["codes"].as<std::string>(), {}, true);
  require_no_constant_columns(codes);
  const DosageTable g = read_dosage_table(vm["genotypes"].as<std::string>());
  std::map<std::string, size_t> genotype_row;
  for (size_t r = 0; r < g.subjects.size(); ++r)
    if (!genotype_row.emplace(g.subjects[r], r).second) throw InputError(g.file + ": subject '" + g.subjects[r] + "' appears twice");
  std::vector<size_t> g_rows;
  std::vector<std::string> missing;
  for (const std::string& id : codes.ids) {
    const auto it = genotype_row.find(id);
    if (it == genotype_row.end()) missing.push_back(id);
    else g_rows.push_back(it->second);
  }
  if (!missing.empty())
    throw InputError(std::to_string(missing.size()) + " subject(s) of " + codes.file + " have no row in " + g.file + ", e.g. '" + missing.front() + "'");
  const Eigen::Index n = static_cast<Eigen::Index>(codes.ids.size());

  Eigen::MatrixXd C = Eigen::MatrixXd::Ones(n, 1);
  std::vector<std::string> covariate_names;
  if (vm.count("subjects")) {
    const CsvTable subjects = read_csv(vm["subjects"].as<std::string>());
    const std::vector<size_t> rows = match_subjects(subjects, codes.ids, codes.file, true);
    const CovariateDesign d = covariate_design(subjects, rows, covariates);
    C.conservativeResize(n, 1 + d.columns.cols());
    C.rightCols(d.columns.cols()) = d.columns;
    covariate_names = d.names;
  }
  const int removed = static_cast<int>(C.cols()) - 1;
  std::vector<Eigen::MatrixXd> region_codes;
  std::vector<std::string> region_names;
  for (const Block& b : codes.blocks) {
    Eigen::MatrixXd Y(n, static_cast<Eigen::Index>(b.columns.size()));
    for (size_t k = 0; k < b.columns.size(); ++k) Y.col(static_cast<Eigen::Index>(k)) = codes.values.col(b.columns[k]);
    region_codes.push_back(Y);
    region_names.push_back(codes.file + ", region " + b.name);
  }
  const RegionAssociation association(region_codes, region_names, C);
  const size_t V = g.variants.size(), R = codes.blocks.size();
  Eigen::MatrixXd r2(static_cast<Eigen::Index>(R), static_cast<Eigen::Index>(V));  // NaN for monomorphic variants
  const size_t chunks = (V + static_cast<size_t>(chunk) - 1) / static_cast<size_t>(chunk);
  Progress progress("association tests", static_cast<long long>(V));
  parallel_for(static_cast<long long>(chunks), threads, [&](long long c) {
    const size_t first = static_cast<size_t>(c) * static_cast<size_t>(chunk), count = std::min<size_t>(static_cast<size_t>(chunk), V - first);
    r2.middleCols(static_cast<Eigen::Index>(first), static_cast<Eigen::Index>(count)) = association.r2(g.columns(g_rows, first, count));
    progress.advance(static_cast<long long>(count));
  });
  progress.finish();

  // Rao's F for one variant (q = 1) equals the exact regression F on (kappa, n - removed - kappa - 1).
  std::vector<double> p_values;
  std::vector<std::array<double, 5>> stats;  // r, wilks, f, df1, df2
  std::vector<std::pair<size_t, size_t>> tests;  // (region, variant)
  long monomorphic = 0;
  for (size_t v = 0; v < V; ++v) {
    if (std::isnan(r2(0, static_cast<Eigen::Index>(v)))) {
      ++monomorphic;
      continue;
    }
    for (size_t b = 0; b < R; ++b) {
      const double rr = r2(static_cast<Eigen::Index>(b), static_cast<Eigen::Index>(v));
      const double p = static_cast<double>(codes.blocks[b].columns.size());
      const double n_eff = static_cast<double>(n - removed);
      const RaoF f = rao_f(1 - rr, p, 1, n_eff - 2);  // error df n - 1 - q with q = 1, as canonical_correlation_tests
      tests.emplace_back(b, v);
      p_values.push_back(std::isnan(f.p_value) ? 1.0 : f.p_value);
      stats.push_back({std::sqrt(rr), 1 - rr, f.f, f.df1, f.df2});
    }
  }
  if (tests.empty()) throw InputError(g.file + ": every variant is monomorphic in the analysed subjects");
  const Eigen::VectorXd q = adjust_p_values(Eigen::Map<const Eigen::VectorXd>(p_values.data(), static_cast<Eigen::Index>(p_values.size())),
                                            Adjustment::BenjaminiHochberg);
  const double bonferroni = vm["alpha"].as<double>() / static_cast<double>(tests.size());
  write_file_atomically(out.path() / "results.csv", [&](std::ostream& f) {
    f << "region,variant,canonical_correlation,wilks,f,df1,df2,p,q\n";
    for (size_t t = 0; t < tests.size(); ++t) {
      f << csv_escape(codes.blocks[tests[t].first].name) << ',' << csv_escape(g.variants[tests[t].second]);
      for (double v : stats[t]) f << ',' << format_number(v);
      f << ',' << format_number(p_values[t]) << ',' << format_number(q[static_cast<Eigen::Index>(t)]) << '\n';
    }
  });
  std::vector<size_t> order(tests.size());
  std::iota(order.begin(), order.end(), 0);
  const size_t top = std::min<size_t>(20, order.size());
  std::partial_sort(order.begin(), order.begin() + static_cast<long>(top), order.end(), [&](size_t a, size_t b) { return p_values[a] < p_values[b]; });
  nlohmann::json summary = study_provenance("associate", command_line);
  summary["codes"] = codes.file;
  summary["genotypes"] = g.file;
  summary["subjects_analysed"] = n;
  summary["covariates"] = covariate_names;
  summary["regions"] = R;
  summary["variants"] = V;
  summary["monomorphic_variants_skipped"] = monomorphic;
  summary["missing_dosages_imputed"] = g.missing;
  summary["tests"] = tests.size();
  summary["bonferroni_threshold"] = bonferroni;
  long significant = 0, fdr = 0;
  for (size_t t = 0; t < tests.size(); ++t) {
    significant += p_values[t] < bonferroni;
    fdr += q[static_cast<Eigen::Index>(t)] < 0.05;
  }
  summary["significant_bonferroni"] = significant;
  summary["significant_q_0.05"] = fdr;
  nlohmann::json hits = nlohmann::json::array();
  for (size_t k = 0; k < top; ++k) {
    const size_t t = order[k];
    hits.push_back({{"region", codes.blocks[tests[t].first].name}, {"variant", g.variants[tests[t].second]},
                    {"canonical_correlation", stats[t][0]}, {"p", p_values[t]}, {"q", q[static_cast<Eigen::Index>(t)]}});
  }
  summary["top"] = hits;
  write_file_atomically(out.path() / "summary.json", [&](std::ostream& f) { f << write_json_text(summary); });
  out.commit();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%zu regions x %zu variants (%ld monomorphic skipped), %ld subjects: %zu tests in %.1fs; Bonferroni threshold %.3g: "
              "%ld significant, %ld at q < 0.05\n", R, V, monomorphic, static_cast<long>(n), tests.size(), seconds, bonferroni,
              significant, fdr);
  if (top > 0)
    std::printf("strongest: %s x %s, r = %.3f, p = %.3g\n", codes.blocks[tests[order[0]].first].name.c_str(),
                g.variants[tests[order[0]].second].c_str(), stats[order[0]][0], p_values[order[0]]);
  std::cout << "results: " << out.destination().string() << "\n";
  return 0;
}

}  // namespace ledvae
