// The normality tables shared by `study eigenprojections` and `study normality`: per column moments,
// KS distance to N(0,1) of the standardised values, Shapiro-Wilk, Anderson-Darling, D'Agostino-Pearson
// and Lilliefors with q-values across all columns (one family per test); per block of two or more
// columns Mardia's skewness and kurtosis and Henze-Zirkler with q-values across blocks.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis/stats/moments.h"
#include "analysis/stats/multiplicity.h"
#include "analysis/stats/multivariate_normality.h"
#include "analysis/stats/normality.h"
#include "studies/study_data.h"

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

// results.csv (one row per column; `leading` adds columns before the statistics, e.g. region and rank),
// blocks.csv; returns the summary counts at the q threshold.
void write_normality_tables(const std::filesystem::path& folder, const NumericTable& table, const NormalityReport& report,
                            const std::vector<std::string>& leading_header,
                            const std::vector<std::vector<std::string>>& leading_cells);
nlohmann::json normality_summary(const NumericTable& table, const NormalityReport& report, double q_threshold);

}  // namespace ledvae
