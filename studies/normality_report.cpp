#include "studies/normality_report.h"

#include <stdexcept>

#include "analysis/errors.h"
#include "analysis/parallel.h"

namespace ledvae {

namespace {

template <typename Get, typename Set>
void adjust(std::vector<ColumnNormality>& c, Adjustment a, Get get, Set set) {
  Eigen::VectorXd p(static_cast<Eigen::Index>(c.size()));
  for (size_t i = 0; i < c.size(); ++i) p[static_cast<Eigen::Index>(i)] = get(c[i]);
  const Eigen::VectorXd q = adjust_p_values(p, a);
  for (size_t i = 0; i < c.size(); ++i) set(c[i], q[static_cast<Eigen::Index>(i)]);
}

}  // namespace

NormalityReport normality_report(const NumericTable& table, Adjustment adjustment, int threads) {
  NormalityReport r;
  r.adjustment = adjustment;
  const Eigen::Index rows = table.values.rows();
  if (rows < 8)
    throw InputError(table.file + ": " + std::to_string(rows) + " rows; the normality tests need at least 8 (20 or more for D'Agostino-Pearson)");
  require_no_constant_columns(table);
  r.columns.resize(static_cast<size_t>(table.values.cols()));
  parallel_for(table.values.cols(), threads, [&](long long c) {
    const Eigen::VectorXd x = table.values.col(c);
    ColumnNormality& out = r.columns[static_cast<size_t>(c)];
    out.moments = moments(x);
    out.ks_distance = ks_distance_to_standard_normal(((x.array() - out.moments.mean) / out.moments.sd).matrix());
    out.shapiro = shapiro_wilk(x);
    out.anderson = anderson_darling(x);
    out.dagostino = dagostino_pearson(x);
    out.lilliefors = lilliefors(x);
    out.note = out.shapiro.note.empty() ? out.dagostino.note : out.shapiro.note;
  });
  adjust(r.columns, adjustment, [](const ColumnNormality& c) { return c.shapiro.p_value; }, [](ColumnNormality& c, double q) { c.q_shapiro = q; });
  adjust(r.columns, adjustment, [](const ColumnNormality& c) { return c.anderson.p_value; }, [](ColumnNormality& c, double q) { c.q_anderson = q; });
  adjust(r.columns, adjustment, [](const ColumnNormality& c) { return c.dagostino.p_value; }, [](ColumnNormality& c, double q) { c.q_dagostino = q; });
  adjust(r.columns, adjustment, [](const ColumnNormality& c) { return c.lilliefors.p_value; }, [](ColumnNormality& c, double q) { c.q_lilliefors = q; });
  for (const Block& b : table.blocks) {
    BlockNormality out;
    out.name = b.name;
    out.columns = static_cast<int>(b.columns.size());
    if (b.columns.size() >= 2) {
      Eigen::MatrixXd X(rows, static_cast<Eigen::Index>(b.columns.size()));
      for (size_t k = 0; k < b.columns.size(); ++k) X.col(static_cast<Eigen::Index>(k)) = table.values.col(b.columns[k]);
      try {
        out.mardia = mardia(X);
        out.henze_zirkler = henze_zirkler(X);
      } catch (const InputError& e) {
        throw InputError(table.file + ", block '" + b.name + "': " + e.what());
      }
      out.tested = true;
    }
    r.blocks.push_back(out);
  }
  std::vector<size_t> tested;
  for (size_t i = 0; i < r.blocks.size(); ++i)
    if (r.blocks[i].tested) tested.push_back(i);
  if (!tested.empty()) {
    Eigen::VectorXd skew(static_cast<Eigen::Index>(tested.size())), kurt(skew.size()), hz(skew.size());
    for (size_t k = 0; k < tested.size(); ++k) {
      skew[static_cast<Eigen::Index>(k)] = r.blocks[tested[k]].mardia.skewness_p;
      kurt[static_cast<Eigen::Index>(k)] = r.blocks[tested[k]].mardia.kurtosis_p;
      hz[static_cast<Eigen::Index>(k)] = r.blocks[tested[k]].henze_zirkler.p_value;
    }
    const Eigen::VectorXd qs = adjust_p_values(skew, adjustment), qk = adjust_p_values(kurt, adjustment),
                          qh = adjust_p_values(hz, adjustment);
    for (size_t k = 0; k < tested.size(); ++k) {
      r.blocks[tested[k]].q_mardia_skewness = qs[static_cast<Eigen::Index>(k)];
      r.blocks[tested[k]].q_mardia_kurtosis = qk[static_cast<Eigen::Index>(k)];
      r.blocks[tested[k]].q_henze_zirkler = qh[static_cast<Eigen::Index>(k)];
    }
  }
  return r;
}

void write_normality_tables(const std::filesystem::path& folder, const NumericTable& table, const NormalityReport& report,
                            const std::vector<std::string>& leading_header,
                            const std::vector<std::vector<std::string>>& leading_cells) {
  std::vector<std::string> header = leading_header;
  for (const char* h : {"column", "n", "mean", "sd", "skewness", "excess_kurtosis", "ks_distance", "shapiro_w", "shapiro_p",
                        "shapiro_q", "anderson_a2", "anderson_p", "anderson_q", "dagostino_k2", "dagostino_p", "dagostino_q",
                        "lilliefors_d", "lilliefors_p", "lilliefors_q", "note"})
    header.push_back(h);
  std::vector<std::vector<std::string>> rows;
  for (size_t c = 0; c < report.columns.size(); ++c) {
    const ColumnNormality& r = report.columns[c];
    std::vector<std::string> row = leading_cells.empty() ? std::vector<std::string>{} : leading_cells[c];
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
  write_csv_table(folder / "results.csv", header, rows);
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
  write_csv_table(folder / "blocks.csv",
                  {"block", "columns", "mardia_skewness", "mardia_skewness_chi2", "mardia_skewness_df", "mardia_skewness_p",
                   "mardia_skewness_q", "mardia_kurtosis", "mardia_kurtosis_z", "mardia_kurtosis_p", "mardia_kurtosis_q",
                   "henze_zirkler", "henze_zirkler_p", "henze_zirkler_q"},
                  block_rows);
}

nlohmann::json normality_summary(const NumericTable& table, const NormalityReport& report, double q_threshold) {
  int sw = 0, ad = 0, dp = 0, lf = 0, any = 0;
  for (const ColumnNormality& c : report.columns) {
    sw += c.q_shapiro < q_threshold;
    ad += c.q_anderson < q_threshold;
    dp += c.q_dagostino < q_threshold;
    lf += c.q_lilliefors < q_threshold;
    any += c.q_shapiro < q_threshold || c.q_anderson < q_threshold || c.q_dagostino < q_threshold || c.q_lilliefors < q_threshold;
  }
  int tested = 0, mardia_rejects = 0, hz_rejects = 0;
  nlohmann::json rejecting = nlohmann::json::array();
  for (const BlockNormality& b : report.blocks) {
    if (!b.tested) continue;
    ++tested;
    const bool m = b.q_mardia_skewness < q_threshold || b.q_mardia_kurtosis < q_threshold;
    const bool h = b.q_henze_zirkler < q_threshold;
    mardia_rejects += m;
    hz_rejects += h;
    if (m || h) rejecting.push_back(b.name);
  }
  double worst_ks = 0;
  std::string worst;
  for (size_t c = 0; c < report.columns.size(); ++c)
    if (report.columns[c].ks_distance > worst_ks) {
      worst_ks = report.columns[c].ks_distance;
      worst = table.columns[c];
    }
  return {{"rows", table.values.rows()},
          {"columns", table.values.cols()},
          {"adjustment", adjustment_name(report.adjustment)},
          {"q_threshold", q_threshold},
          {"columns_rejecting", {{"shapiro_wilk", sw}, {"anderson_darling", ad}, {"dagostino_pearson", dp}, {"lilliefors", lf}, {"any", any}}},
          {"blocks_tested", tested},
          {"blocks_rejecting", {{"mardia", mardia_rejects}, {"henze_zirkler", hz_rejects}}},
          {"blocks_rejecting_names", rejecting},
          {"largest_ks_distance", {{"column", worst}, {"distance", worst_ks}}},
          {"skipped_columns", table.skipped}};
}

}  // namespace ledvae
