// The GWAS figures: a Manhattan plot (-log10 p against the genome position, chromosomes in the order
// they came, alternating colours, dashed genome-wide and suggestive lines) and a QQ plot of observed
// against expected -log10 p per test with its lambda_GC in the legend.
#pragma once
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace ledvae {

struct ManhattanPoint {
  std::string chrom;
  long long pos = 0;
  double minus_log10_p = 0;
};

struct QqSeries {
  std::string name;
  double lambda_gc = 0;
  std::vector<std::pair<double, double>> points;  // (expected, observed)
};

void render_manhattan_png(const std::vector<ManhattanPoint>& points, double genome_wide, double suggestive, const std::string& title,
                          const std::filesystem::path& png);
void render_gwas_qq_png(const std::vector<QqSeries>& series, const std::filesystem::path& png);

}  // namespace ledvae
