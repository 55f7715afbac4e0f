#include "studies/normality_report.h"

#include "analysis/core/errors.h"
#include "analysis/core/parallel.h"

namespace ledvae {

namespace {

template <typename Get, typename Set>
void adjust(std::vector<ColumnNormality>& c, Adjustment a, Get get, Set set) {
  Eigen::VectorXd p(static_cast<Eigen::Index>(c.size()));
  for (size_t i = 0; i < c.size(); ++i) p[static_cast<Eigen::Index>(i)] = get(c[i]);
  const Eigen::VectorXd q = adjust_p_values(p, a);
  for (size_t i = 0; i < c.size(); ++i) set(c[i], q[static_cast<Eigen::Index>(i)]);
}

// The univariate tests of every column, q-values within each test's family.
std::vector<ColumnNormality> test_columns(const NumericTable& table, Adjustment adjustment, int threads) {
  std::vector<ColumnNormality> columns(static_cast<size_t>(table.values.cols()));
  parallel_for(table.values.cols(), threads, [&](long long c) {
    const Eigen::VectorXd x = table.values.col(c);
    ColumnNormality& out = columns[static_cast<size_t>(c)];
    out.moments = moments(x);
    out.ks_distance = ks_distance_to_standard_normal(((x.array() - out.moments.mean) / out.moments.sd).matrix());
    out.shapiro = shapiro_wilk(x);
    out.anderson = anderson_darling(x);
    out.dagostino = dagostino_pearson(x);
    out.lilliefors = lilliefors(x);
    out.note = out.shapiro.note.empty() ? out.dagostino.note : out.shapiro.note;
  });
  adjust(columns, adjustment, [](const ColumnNormality& c) { return c.shapiro.p_value; }, [](ColumnNormality& c, double q) { c.q_shapiro = q; });
  adjust(columns, adjustment, [](const ColumnNormality& c) { return c.anderson.p_value; }, [](ColumnNormality& c, double q) { c.q_anderson = q; });
  adjust(columns, adjustment, [](const ColumnNormality& c) { return c.dagostino.p_value; }, [](ColumnNormality& c, double q) { c.q_dagostino = q; });
  adjust(columns, adjustment, [](const ColumnNormality& c) { return c.lilliefors.p_value; }, [](ColumnNormality& c, double q) { c.q_lilliefors = q; });
  return columns;
}

// Mardia and Henze-Zirkler on every block of two or more columns (q-values not yet set).
std::vector<BlockNormality> test_blocks(const NumericTable& table) {
  std::vector<BlockNormality> blocks;
  for (const Block& b : table.blocks) {
    BlockNormality out;
    out.name = b.name;
    out.columns = static_cast<int>(b.columns.size());
    if (b.columns.size() >= 2) {
      Eigen::MatrixXd X(table.values.rows(), static_cast<Eigen::Index>(b.columns.size()));
      for (size_t k = 0; k < b.columns.size(); ++k) X.col(static_cast<Eigen::Index>(k)) = table.values.col(b.columns[k]);
      try {
        out.mardia = mardia(X);
        out.henze_zirkler = henze_zirkler(X);
      } catch (const InputError& e) {
        throw InputError(table.file + ", block '" + b.name + "': " + e.what());
      }
      out.tested = true;
    }
    blocks.push_back(out);
  }
  return blocks;
}

// q-values across the tested blocks, one family per test.
void adjust_blocks(std::vector<BlockNormality>& blocks, Adjustment adjustment) {
  std::vector<size_t> tested;
  for (size_t i = 0; i < blocks.size(); ++i)
    if (blocks[i].tested) tested.push_back(i);
  if (tested.empty()) return;
  Eigen::VectorXd skew(static_cast<Eigen::Index>(tested.size())), kurt(skew.size()), hz(skew.size());
  for (size_t k = 0; k < tested.size(); ++k) {
    skew[static_cast<Eigen::Index>(k)] = blocks[tested[k]].mardia.skewness_p;
    kurt[static_cast<Eigen::Index>(k)] = blocks[tested[k]].mardia.kurtosis_p;
    hz[static_cast<Eigen::Index>(k)] = blocks[tested[k]].henze_zirkler.p_value;
  }
  const Eigen::VectorXd qs = adjust_p_values(skew, adjustment), qk = adjust_p_values(kurt, adjustment),
                        qh = adjust_p_values(hz, adjustment);
  for (size_t k = 0; k < tested.size(); ++k) {
    blocks[tested[k]].q_mardia_skewness = qs[static_cast<Eigen::Index>(k)];
    blocks[tested[k]].q_mardia_kurtosis = qk[static_cast<Eigen::Index>(k)];
    blocks[tested[k]].q_henze_zirkler = qh[static_cast<Eigen::Index>(k)];
  }
}

}  // namespace

NormalityReport normality_report(const NumericTable& table, Adjustment adjustment, int threads) {
  const Eigen::Index rows = table.values.rows();
  if (rows < 8)
    throw InputError(table.file + ": " + std::to_string(rows) + " rows; the normality tests need at least 8 (20 or more for D'Agostino-Pearson)");
  require_no_constant_columns(table);
  NormalityReport r;
  r.adjustment = adjustment;
  r.columns = test_columns(table, adjustment, threads);
  r.blocks = test_blocks(table);
  adjust_blocks(r.blocks, adjustment);
  return r;
}

void write_normality_tables(const StudyOutput& out, const NumericTable& table, const NormalityReport& report,
                            const LeadingColumns& leading) {
  std::vector<std::string> header = leading.header;
  for (const char* h : {"column", "n", "mean", "sd", "skewness", "excess_kurtosis", "ks_distance", "shapiro_w", "shapiro_p",
                        "shapiro_q", "anderson_a2", "anderson_p", "anderson_q", "dagostino_k2", "dagostino_p", "dagostino_q",
                        "lilliefors_d", "lilliefors_p", "lilliefors_q", "note"})
    header.push_back(h);
  std::vector<std::vector<std::string>> rows;
  for (size_t c = 0; c < report.columns.size(); ++c) {
    const ColumnNormality& r = report.columns[c];
    std::vector<std::string> row = leading.cells.empty() ? std::vector<std::string>{} : leading.cells[c];
    row.push_back(table.columns[c]);
    row.push_back(std::to_string(r.moments.n));
    for (double v : {r.moments.mean, r.moments.sd, r.moments.skewness, r.moments.excess_kurtosis, r.ks_distance,
                     r.shapiro.statistic, r.shapiro.p_value, r.q_shapiro, r.anderson.a2, r.anderson.p_value, r.q_anderson,
                     r.dagostino.statistic, r.dagostino.p_value, r.q_dagostino, r.lilliefors.statistic,
                     r.lilliefors.p_value, r.q_lilliefors})
      row.push_back(format_number(v));
    row.push_back(r.note);
    rows.push_back(row);
  }
  out.write_csv("results.csv", header, rows);
  std::vector<std::vector<std::string>> block_rows;
  for (const BlockNormality& b : report.blocks) {
    std::vector<std::string> row = {b.name, std::to_string(b.columns)};
    if (b.tested) {
      for (double v : {b.mardia.skewness, b.mardia.skewness_statistic, b.mardia.skewness_df, b.mardia.skewness_p,
                       b.q_mardia_skewness, b.mardia.kurtosis, b.mardia.kurtosis_z, b.mardia.kurtosis_p,
                       b.q_mardia_kurtosis, b.henze_zirkler.statistic, b.henze_zirkler.p_value, b.q_henze_zirkler})
        row.push_back(format_number(v));
    } else {
      row.resize(14, "NA");
    }
    block_rows.push_back(row);
  }
  out.write_csv("blocks.csv",
                {"block", "columns", "mardia_skewness", "mardia_skewness_chi2", "mardia_skewness_df", "mardia_skewness_p",
                 "mardia_skewness_q", "mardia_kurtosis", "mardia_kurtosis_z", "mardia_kurtosis_p", "mardia_kurtosis_q",
                 "henze_zirkler", "henze_zirkler_p", "henze_zirkler_q"},
                block_rows);
}

void to_json(nlohmann::json& j, const NormalityCounts& c) {
  const auto& col = c.columns_rejecting;
  j = {{"rows", c.rows},
       {"columns", c.columns},
       {"adjustment", adjustment_name(c.adjustment)},
       {"q_threshold", c.q_threshold},
       {"columns_rejecting", {{"shapiro_wilk", col.shapiro_wilk}, {"anderson_darling", col.anderson_darling},
                              {"dagostino_pearson", col.dagostino_pearson}, {"lilliefors", col.lilliefors}, {"any", col.any}}},
       {"blocks_tested", c.blocks_tested},
       {"blocks_rejecting", {{"mardia", c.blocks_rejecting.mardia}, {"henze_zirkler", c.blocks_rejecting.henze_zirkler}}},
       {"blocks_rejecting_names", c.blocks_rejecting_names},
       {"largest_ks_distance", {{"column", c.largest_ks_column}, {"distance", c.largest_ks_distance}}},
       {"skipped_columns", c.skipped_columns}};
}

void from_json(const nlohmann::json& j, NormalityCounts& c) {
  c.rows = j.at("rows").get<long long>();
  c.columns = j.at("columns").get<long long>();
  c.adjustment = parse_adjustment(j.at("adjustment").get<std::string>());
  c.q_threshold = j.at("q_threshold").get<double>();
  const auto& col = j.at("columns_rejecting");
  c.columns_rejecting.shapiro_wilk = col.at("shapiro_wilk").get<int>();
  c.columns_rejecting.anderson_darling = col.at("anderson_darling").get<int>();
  c.columns_rejecting.dagostino_pearson = col.at("dagostino_pearson").get<int>();
  c.columns_rejecting.lilliefors = col.at("lilliefors").get<int>();
  c.columns_rejecting.any = col.at("any").get<int>();
  c.blocks_tested = j.at("blocks_tested").get<int>();
  c.blocks_rejecting.mardia = j.at("blocks_rejecting").at("mardia").get<int>();
  c.blocks_rejecting.henze_zirkler = j.at("blocks_rejecting").at("henze_zirkler").get<int>();
  c.blocks_rejecting_names = j.at("blocks_rejecting_names").get<std::vector<std::string>>();
  c.largest_ks_column = j.at("largest_ks_distance").at("column").get<std::string>();
  c.largest_ks_distance = j.at("largest_ks_distance").at("distance").get<double>();
  c.skipped_columns = j.at("skipped_columns").get<std::vector<std::string>>();
}

NormalityCounts normality_counts(const NumericTable& table, const NormalityReport& report, double q_threshold) {
  NormalityCounts n;
  n.rows = table.values.rows();
  n.columns = table.values.cols();
  n.adjustment = report.adjustment;
  n.q_threshold = q_threshold;
  auto& col = n.columns_rejecting;
  for (size_t c = 0; c < report.columns.size(); ++c) {
    const ColumnNormality& r = report.columns[c];
    col.shapiro_wilk += r.q_shapiro < q_threshold;
    col.anderson_darling += r.q_anderson < q_threshold;
    col.dagostino_pearson += r.q_dagostino < q_threshold;
    col.lilliefors += r.q_lilliefors < q_threshold;
    col.any += r.q_shapiro < q_threshold || r.q_anderson < q_threshold || r.q_dagostino < q_threshold || r.q_lilliefors < q_threshold;
    if (r.ks_distance > n.largest_ks_distance) {
      n.largest_ks_distance = r.ks_distance;
      n.largest_ks_column = table.columns[c];
    }
  }
  for (const BlockNormality& b : report.blocks) {
    if (!b.tested) continue;
    ++n.blocks_tested;
    const bool m = b.q_mardia_skewness < q_threshold || b.q_mardia_kurtosis < q_threshold;
    const bool h = b.q_henze_zirkler < q_threshold;
    n.blocks_rejecting.mardia += m;
    n.blocks_rejecting.henze_zirkler += h;
    if (m || h) n.blocks_rejecting_names.push_back(b.name);
  }
  n.skipped_columns = table.skipped;
  return n;
}

}  // namespace ledvae
