// `study compare`: per region (block of code columns) the group test, label-permutation p-values,
// q-values across regions, per-latent Welch t / Cohen's d, and with --model decoded effect maps.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cctype>
#include <limits>
#include <cstdio>
#include <iostream>
#include <map>
#include <set>

#include "analysis/errors.h"
#include "analysis/files.h"
#include "analysis/model_directory.h"
#include "analysis/normals.h"
#include "analysis/parallel.h"
#include "analysis/random.h"
#include "analysis/stats/group_tests.h"
#include "analysis/stats/multiplicity.h"
#include "encoder/runtime.h"
#include "encoder/trained_model.h"
#include "studies/effect_maps.h"
#include "studies/options.h"
#include "studies/studies.h"
#include "studies/study_data.h"
#include "viz/charts.h"
#include "viz/display.h"
#include "viz/render.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

Eigen::MatrixXd block_values(const NumericTable& t, const Block& b, const std::vector<size_t>& rows) {
  Eigen::MatrixXd Y(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(b.columns.size()));
  for (size_t i = 0; i < rows.size(); ++i)
    for (size_t k = 0; k < b.columns.size(); ++k) Y(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = t.values(static_cast<Eigen::Index>(rows[i]), b.columns[k]);
  return Y;
}

struct RegionResult {
  std::string test;
  double statistic = 0, f = 0, df1 = 0, df2 = 0, p = 1, permutation_p = std::nan("");
  double wilks = std::nan(""), wilks_f = std::nan(""), wilks_p = std::nan(""), shrinkage = 0;
  double q = 1, permutation_q = std::nan("");
  double condition_number = 0;  // of the block's covariance: large values mean near-collinear latents
};

}  // namespace

int compare_study(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  o.add_options()
      ("codes", po::value<std::string>()->required(), "codes CSV (subject column + <region>_<k> columns), e.g. from ledvae encode")
      ("subjects", po::value<std::string>()->required(), "subjects CSV with a `subject` column, the group column and any covariates")
      ("group", po::value<std::string>()->required(), "column of --subjects holding the group labels")
      ("reference", po::value<std::string>(), "reference group level (default: the first level in sorted order)")
      ("covariates", po::value<std::string>()->default_value(""), "comma-separated covariate columns (numeric as is, others dummy-coded): MANCOVA")
      ("permutations", po::value<long>()->default_value(9999), "label permutations per region (0: none); p = (b + 1) / (m + 1)")
      ("seed", po::value<std::uint64_t>()->default_value(1), "seed of the permutations")
      ("shrinkage", po::bool_switch(), "Ledoit-Wolf shrinkage of the pooled covariance (two groups, no covariates; read the permutation p)")
      ("model", po::value<std::string>(), "trained model directory: also write decoded effect maps (effect_<level>.ply/.csv)")
      ("out", po::value<std::string>()->default_value("results/compare"), "results folder")
      ("force", po::bool_switch(), "replace --out if it exists")
      ("adjust", po::value<std::string>()->default_value("bh"), "multiplicity adjustment across regions (and across latents): bh, by, holm, bonferroni")
      ("threads", po::value<int>()->default_value(0), "worker threads (0: all cores)")
      ("device", po::value<std::string>()->default_value("cpu"), "cpu or cuda (for --model)");
  po::variables_map vm;
  if (!parse_options("study compare", "--codes codes.csv --subjects subjects.csv --group COLUMN [--reference LEVEL] [--covariates a,b] [--model MODEL_DIR]",
                     "Per region: Hotelling's T^2 for two groups, one-way MANOVA (Pillai, Wilks) for more, the linear\n"
                     "model codes ~ group + covariates (MANCOVA) with --covariates; a permutation p-value (labels, or\n"
                     "Freedman-Lane residuals with covariates), q-values across regions, Welch t and Cohen's d per latent.",
                     o, args, vm))
    return 0;
  const Adjustment adjustment = parse_adjustment(vm["adjust"].as<std::string>());
  const long permutations = vm["permutations"].as<long>();
  if (permutations < 0) throw UsageError("--permutations must be 0 or more");
  const int threads = threads_option(vm);
  const std::vector<std::string> covariates = split_list(vm["covariates"].as<std::string>());
  const bool shrinkage = vm["shrinkage"].as<bool>();
  StagedDirectory out(vm["out"].as<std::string>(), vm["force"].as<bool>());

  const NumericTable codes = read_numeric_table(vm["codes"].as<std::string>(), {}, true);
  const CsvTable subjects = read_csv(vm["subjects"].as<std::string>());
  const std::string group_name = vm["group"].as<std::string>();
  const int group_col = subjects.column(group_name);
  const std::vector<size_t> rows = match_subjects(subjects, codes.ids, codes.file);
  require_no_constant_columns(codes);

  std::vector<std::string> labels;
  std::map<std::string, int> count;
  for (size_t r : rows) {
    const std::string& label = subjects.rows[r][static_cast<size_t>(group_col)];
    if (is_missing_cell(label))
      throw InputError(subjects.file + ": line " + std::to_string(subjects.line_numbers[r]) + ": subject '" +
                       subjects.rows[r][static_cast<size_t>(subjects.column("subject"))] + "' has no " + group_name + " label");
    labels.push_back(label);
    ++count[label];
  }
  if (count.size() < 2) throw InputError(subjects.file + ", column '" + group_name + "': only one group ('" + labels.front() + "')");
  std::vector<std::string> levels;
  for (const auto& [level, n] : count) levels.push_back(level);
  std::string reference = levels.front();
  if (vm.count("reference")) {
    reference = vm["reference"].as<std::string>();
    if (!count.count(reference)) throw UsageError("--reference '" + reference + "' is not a level of " + group_name);
  }
  std::vector<std::string> others;
  for (const auto& l : levels)
    if (l != reference) others.push_back(l);
  const bool two_groups = levels.size() == 2 && covariates.empty();
  if (shrinkage && !two_groups) throw UsageError("--shrinkage applies to two groups without covariates");
  size_t widest = 0;
  for (const Block& b : codes.blocks) widest = std::max(widest, b.columns.size());
  if (!shrinkage)
    for (const auto& [level, n] : count)
      if (n < static_cast<int>(widest) + 1)
        throw InputError("group '" + level + "' of " + group_name + " has " + std::to_string(n) + " subject(s); the per-region test on " +
                         std::to_string(widest) + " latents needs at least " + std::to_string(widest + 1) + " per group");

  const CovariateDesign cov = covariate_design(subjects, rows, covariates);
  const Eigen::Index n = static_cast<Eigen::Index>(rows.size());
  Eigen::MatrixXd X_reduced(n, 1 + cov.columns.cols()), X_full(n, 1 + cov.columns.cols() + static_cast<Eigen::Index>(others.size()));
  X_reduced.col(0).setOnes();
  X_reduced.rightCols(cov.columns.cols()) = cov.columns;
  X_full.leftCols(X_reduced.cols()) = X_reduced;
  for (size_t k = 0; k < others.size(); ++k)
    for (Eigen::Index i = 0; i < n; ++i) X_full(i, X_reduced.cols() + static_cast<Eigen::Index>(k)) = labels[static_cast<size_t>(i)] == others[k];

  std::vector<size_t> reference_rows, all_rows(static_cast<size_t>(n));
  std::map<std::string, std::vector<size_t>> rows_of;
  for (size_t i = 0; i < labels.size(); ++i) {
    all_rows[i] = i;
    rows_of[labels[i]].push_back(i);
  }
  std::vector<RegionResult> results(codes.blocks.size());
  for (size_t b = 0; b < codes.blocks.size(); ++b) {
    const Block& block = codes.blocks[b];
    RegionResult& r = results[b];
    PermutationOptions po;
    po.permutations = permutations;
    po.seed = splitmix64(vm["seed"].as<std::uint64_t>() + b);
    po.threads = threads;
    po.progress_label = "permutations, " + block.name;
    {
      Eigen::MatrixXd Y = block_values(codes, block, all_rows);
      Y.rowwise() -= Y.colwise().mean();
      const Eigen::VectorXd l = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Y.transpose() * Y, Eigen::EigenvaluesOnly).eigenvalues();
      r.condition_number = l.minCoeff() > 0 ? l.maxCoeff() / l.minCoeff() : std::numeric_limits<double>::infinity();
    }
    try {
      if (two_groups) {
        const Eigen::MatrixXd a = block_values(codes, block, rows_of[others[0]]), ref = block_values(codes, block, rows_of[reference]);
        const CovarianceMethod method = shrinkage ? CovarianceMethod::Shrinkage : CovarianceMethod::Pooled;
        const HotellingResult h = hotelling_two_sample(a, ref, method);
        r.test = shrinkage ? "hotelling-shrinkage" : "hotelling";
        r.statistic = h.t2;
        r.f = h.f;
        r.df1 = h.df1;
        r.df2 = h.df2;
        r.p = h.p_value;
        r.shrinkage = h.shrinkage;
        if (permutations > 0) r.permutation_p = hotelling_permutation(a, ref, method, po).p_value;
      } else {
        const Eigen::MatrixXd Y = block_values(codes, block, all_rows);
        const LinearHypothesisResult h = multivariate_linear_hypothesis(Y, X_reduced, X_full);
        r.test = covariates.empty() ? "manova-pillai" : "mancova-pillai";
        r.statistic = h.pillai;
        r.f = h.pillai_f;
        r.df1 = h.pillai_df1;
        r.df2 = h.pillai_df2;
        r.p = h.pillai_p;
        r.wilks = h.wilks;
        r.wilks_f = h.wilks_f;
        r.wilks_p = h.wilks_p;
        if (permutations > 0) r.permutation_p = linear_hypothesis_permutation(Y, X_reduced, X_full, po).p_value;
      }
    } catch (const InputError& e) {
      throw InputError(codes.file + ", region '" + block.name + "': " + e.what());
    }
  }
  {
    Eigen::VectorXd p(static_cast<Eigen::Index>(results.size())), pp(p.size());
    for (size_t b = 0; b < results.size(); ++b) {
      p[static_cast<Eigen::Index>(b)] = results[b].p;
      pp[static_cast<Eigen::Index>(b)] = permutations > 0 ? results[b].permutation_p : 1.0;
    }
    const Eigen::VectorXd q = adjust_p_values(p, adjustment), pq = adjust_p_values(pp, adjustment);
    for (size_t b = 0; b < results.size(); ++b) {
      results[b].q = q[static_cast<Eigen::Index>(b)];
      if (permutations > 0) results[b].permutation_q = pq[static_cast<Eigen::Index>(b)];
    }
  }
  std::vector<std::string> header = {"region", "latents", "test"};
  for (const auto& l : levels) header.push_back("n_" + l);
  for (const char* h : {"statistic", "f", "df1", "df2", "p", "q", "permutation_p", "permutation_q", "wilks", "wilks_f", "wilks_p", "shrinkage", "condition_number"})
    header.push_back(h);
  std::vector<std::vector<std::string>> table;
  for (size_t b = 0; b < results.size(); ++b) {
    const RegionResult& r = results[b];
    std::vector<std::string> row = {codes.blocks[b].name, std::to_string(codes.blocks[b].columns.size()), r.test};
    for (const auto& l : levels) row.push_back(std::to_string(count[l]));
    for (double v : {r.statistic, r.f, r.df1, r.df2, r.p, r.q, r.permutation_p, r.permutation_q, r.wilks, r.wilks_f, r.wilks_p, r.shrinkage, r.condition_number})
      row.push_back(format_number(v));
    table.push_back(row);
  }
  write_csv_table(out.path() / "results.csv", header, table);

  // Per latent, each level against the reference.
  std::vector<std::vector<std::string>> latent_rows;
  std::vector<WelchResult> welch;
  for (const std::string& level : others)
    for (const Block& block : codes.blocks)
      for (int c : block.columns) {
        Eigen::VectorXd a(static_cast<Eigen::Index>(rows_of[level].size())), ref(static_cast<Eigen::Index>(rows_of[reference].size()));
        for (size_t i = 0; i < rows_of[level].size(); ++i) a[static_cast<Eigen::Index>(i)] = codes.values(static_cast<Eigen::Index>(rows_of[level][i]), c);
        for (size_t i = 0; i < rows_of[reference].size(); ++i) ref[static_cast<Eigen::Index>(i)] = codes.values(static_cast<Eigen::Index>(rows_of[reference][i]), c);
        welch.push_back(welch_t(a, ref));
        latent_rows.push_back({block.name, codes.columns[static_cast<size_t>(c)], level, reference});
      }
  Eigen::VectorXd wp(static_cast<Eigen::Index>(welch.size()));
  for (size_t i = 0; i < welch.size(); ++i) wp[static_cast<Eigen::Index>(i)] = welch[i].p_value;
  const Eigen::VectorXd wq = adjust_p_values(wp, adjustment);
  for (size_t i = 0; i < welch.size(); ++i)
    for (double v : {welch[i].mean_difference, welch[i].t, welch[i].df, welch[i].p_value, wq[static_cast<Eigen::Index>(i)], welch[i].cohens_d})
      latent_rows[i].push_back(format_number(v));
  write_csv_table(out.path() / "latents.csv", {"region", "latent", "level", "reference", "difference", "welch_t", "df", "p", "q", "cohens_d"}, latent_rows);

  nlohmann::json summary = study_provenance("compare", command_line);
  summary["codes"] = codes.file;
  summary["subjects"] = subjects.file;
  summary["group"] = group_name;
  summary["reference"] = reference;
  summary["levels"] = nlohmann::json::object();
  for (const auto& l : levels) summary["levels"][l] = count[l];
  summary["covariates"] = cov.names;
  summary["test"] = results.empty() ? "" : results.front().test;
  summary["permutations"] = permutations;
  summary["seed"] = vm["seed"].as<std::uint64_t>();
  summary["adjustment"] = adjustment_name(adjustment);
  nlohmann::json significant = nlohmann::json::array(), regions = nlohmann::json::array();
  for (size_t b = 0; b < results.size(); ++b) {
    regions.push_back({{"region", codes.blocks[b].name}, {"p", results[b].p}, {"q", results[b].q},
                       {"permutation_p", permutations > 0 ? nlohmann::json(results[b].permutation_p) : nlohmann::json()}});
    if (results[b].q < 0.05) significant.push_back(codes.blocks[b].name);
  }
  summary["regions"] = regions;
  summary["significant_at_q_0.05"] = significant;
  if (display_available()) {
    std::vector<std::string> names;
    std::vector<double> minus_log_q;
    for (size_t b = 0; b < results.size(); ++b) {
      names.push_back(codes.blocks[b].name);
      minus_log_q.push_back(-std::log10(std::max(results[b].q, 1e-300)));
    }
    ChartOptions chart;
    chart.title = "group difference per region (dashed: q = 0.05)";
    chart.y_label = "-log10 q";
    chart.width = 720;
    render_bar_chart_png(names, minus_log_q, -std::log10(0.05), out.path() / "minus_log10_q.png", chart);
    summary["figures"] = {"minus_log10_q.png"};
  } else {
    record_figures_skipped(summary);
  }

  if (vm.count("model")) {
    configure_torch({vm["device"].as<std::string>(), threads});
    const auto model = TrainedModel::load(vm["model"].as<std::string>(), vm["device"].as<std::string>());
    const std::vector<int> latent_cols = model_latent_columns(*model, codes);
    const std::vector<std::string> vertex_region = vertex_regions(*model);
    const Mesh& tmpl = model->template_mesh();
    const Vertices normals = vertex_normals(tmpl.V, tmpl.F);
    auto mean_code = [&](const std::vector<size_t>& members) {
      Eigen::RowVectorXd m = Eigen::RowVectorXd::Zero(static_cast<Eigen::Index>(latent_cols.size()));
      for (size_t i : members)
        for (size_t k = 0; k < latent_cols.size(); ++k) m[static_cast<Eigen::Index>(k)] += codes.values(static_cast<Eigen::Index>(i), latent_cols[k]);
      return Eigen::RowVectorXd(m / static_cast<double>(members.size()));
    };
    const Eigen::RowVectorXd ref_code = mean_code(rows_of[reference]);
    nlohmann::json maps = nlohmann::json::object();
    for (const std::string& level : others) {
      const Eigen::RowVectorXd level_code = mean_code(rows_of[level]);
      const int R = static_cast<int>(model->region_names().size()), kappa = model->kappa();
      Eigen::MatrixXd batch(R + 2, ref_code.size());
      batch.row(0) = ref_code;
      batch.row(1) = level_code;
      for (int r = 0; r < R; ++r) {
        batch.row(2 + r) = ref_code;
        batch.row(2 + r).segment(r * kappa, kappa) = level_code.segment(r * kappa, kappa);
      }
      const std::vector<Vertices> decoded = model->generate(batch);
      std::vector<NamedField> fields = {{"displacement", normal_displacement(decoded[0], decoded[1], normals)}};
      nlohmann::json peaks = nlohmann::json::object();
      for (int r = 0; r < R; ++r) {
        const Eigen::VectorXd d = normal_displacement(decoded[0], decoded[2 + static_cast<size_t>(r)], normals);
        fields.push_back({"displacement_" + model->region_names()[static_cast<size_t>(r)], d});
        double peak = 0;
        for (int v : model->region_vertices()[static_cast<size_t>(r)]) peak = std::max(peak, std::fabs(d[v]));
        peaks[model->region_names()[static_cast<size_t>(r)]] = peak;
      }
      Mesh shape = tmpl;
      shape.V = decoded[0];
      std::string stem = "effect_" + level;  // the level as a safe file name
      for (char& ch : stem)
        if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-') ch = '_';
      write_displacement_files(out.path() / stem, shape, vertex_region, fields);
      maps[level] = {{"files", {stem + ".ply", stem + ".csv"}}, {"peak_in_region_displacement", peaks},
                     {"max_abs_displacement", fields[0].second.cwiseAbs().maxCoeff()}};
      if (display_available()) {  // the whole difference, and each region's part on one colour scale
        RenderOptions whole;
        whole.width = 640;
        whole.height = 560;
        whole.field = ScalarField{fields[0].second, ColourMap::Diverging, 0.0, level + " - " + reference + " (units)"};
        render_mesh_png(shape, out.path() / (stem + ".png"), whole);
        double scale = 0;
        for (size_t f = 1; f < fields.size(); ++f) scale = std::max(scale, fields[f].second.cwiseAbs().maxCoeff());
        std::vector<std::vector<GridCell>> cells;
        for (int r = 0; r < R; ++r) {
          if (r % 4 == 0) cells.emplace_back();
          const std::string& name = model->region_names()[static_cast<size_t>(r)];
          char caption[96];
          std::snprintf(caption, sizeof caption, "%s", name.c_str());
          for (size_t b = 0; b < results.size(); ++b)
            if (codes.blocks[b].name == name) std::snprintf(caption, sizeof caption, "%s  q = %.2g", name.c_str(), results[b].q);
          cells.back().push_back({decoded[0], Colours(), ScalarField{fields[1 + static_cast<size_t>(r)].second, ColourMap::Diverging, scale, "units"},
                                  caption});
        }
        GridOptions grid;
        grid.title = level + " - " + reference + ": each region's code difference alone, decoded";
        render_grid_png(shape, cells, out.path() / (stem + "_regions.png"), grid);
        maps[level]["figures"] = {stem + ".png", stem + "_regions.png"};
      }
    }
    summary["effect_maps"] = maps;
    summary["model"] = fs::absolute(vm["model"].as<std::string>()).lexically_normal().string();
  }
  write_file_atomically(out.path() / "summary.json", [&](std::ostream& f) { f << write_json_text(summary); });
  out.commit();

  std::printf("%s by %s (reference %s), %s%s, %ld permutations\n", codes.file.c_str(), group_name.c_str(), reference.c_str(),
              results.empty() ? "" : results.front().test.c_str(), cov.names.empty() ? "" : (", covariates " + vm["covariates"].as<std::string>()).c_str(),
              permutations);
  std::printf("%-14s %12s %10s %10s %10s\n", "region", "statistic", "p", "perm p", "q");
  for (size_t b = 0; b < results.size(); ++b)
    std::printf("%-14s %12.4g %10.3g %10.3g %10.3g%s\n", codes.blocks[b].name.c_str(), results[b].statistic, results[b].p,
                results[b].permutation_p, results[b].q, results[b].q < 0.05 ? "  *" : "");
  std::cout << "results: " << out.destination().string() << "\n";
  return 0;
}

}  // namespace ledvae
