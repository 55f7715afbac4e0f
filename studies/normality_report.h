// The normality tables shared by `study eigenprojections` and `study normality`: per column moments,
// KS distance to N(0,1) of the standardised values, Shapiro-Wilk, Anderson-Darling, D'Agostino-Pearson
// and Lilliefors with q-values across all columns (one family per test); per block of two or more
// columns Mardia's skewness and kurtosis and Henze-Zirkler with q-values across blocks.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis/stats/moments.h"
#include "analysis/stats/multiplicity.h"
#include "analysis/stats/multivariate_normality.h"
#include "analysis/stats/normality.h"
#include "studies/study_data.h"
#include "studies/study_output.h"

namespace ledvae {

struct ColumnNormality {
  Moments moments;
  double ks_distance = 0;
  TestResult shapiro, dagostino, lilliefors;
  AndersonDarlingResult anderson;
  double q_shapiro = 1, q_anderson = 1, q_dagostino = 1, q_lilliefors = 1;
  std::string note;
};

struct BlockNormality {
  std::string name;
  int columns = 0;
  bool tested = false;  // single-column blocks get no multivariate test
  MardiaResult mardia;
  HenzeZirklerResult henze_zirkler;
  double q_mardia_skewness = 1, q_mardia_kurtosis = 1, q_henze_zirkler = 1;
};

struct NormalityReport {
  std::vector<ColumnNormality> columns;
  std::vector<BlockNormality> blocks;
  Adjustment adjustment = Adjustment::BenjaminiHochberg;
};

// InputError naming the column or block for anything untestable (fewer than 8 rows, a constant).
NormalityReport normality_report(const NumericTable& table, Adjustment adjustment, int threads);

// Columns of results.csv before the statistics (e.g. region and rank): a header and one row of cells
// per table column; empty for none.
struct LeadingColumns {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> cells;
};

// results.csv (one row per column, `leading` first) and blocks.csv (one row per block).
void write_normality_tables(const StudyOutput& out, const NumericTable& table, const NormalityReport& report,
                            const LeadingColumns& leading = {});

// The counts at the q threshold: the "normality" block of summary.json.
struct NormalityCounts {
  struct Columns {
    int shapiro_wilk = 0, anderson_darling = 0, dagostino_pearson = 0, lilliefors = 0, any = 0;
  };
  struct Blocks {
    int mardia = 0, henze_zirkler = 0;  // Mardia: skewness or kurtosis q below the threshold
  };
  long long rows = 0, columns = 0;
  Adjustment adjustment = Adjustment::BenjaminiHochberg;  // JSON: its name (bh, by, holm, bonferroni)
  double q_threshold = 0.05;
  Columns columns_rejecting;
  int blocks_tested = 0;
  Blocks blocks_rejecting;
  std::vector<std::string> blocks_rejecting_names;  // by either test
  std::string largest_ks_column;                    // JSON: largest_ks_distance {column, distance}
  double largest_ks_distance = 0;
  std::vector<std::string> skipped_columns;         // NumericTable::skipped
};
void to_json(nlohmann::json& j, const NormalityCounts& c); void from_json(const nlohmann::json& j, NormalityCounts& c);

NormalityCounts normality_counts(const NumericTable& table, const NormalityReport& report, double q_threshold);

}  // namespace ledvae
