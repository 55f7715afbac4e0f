// `ledvae evaluate`: reconstruction error of a trained model on a split of its dataset, and, with the
// synthetic population's factors.csv, how the codes carry the true factors: per region the first
// canonical correlation between mu_w and w's true factors, and the mean |correlation| of mu_w with
// every other region's factors.
#include <cmath>
#include <cstdio>
#include <iostream>

#include "analysis/stats/canonical_correlation.h"
#include "analysis/coordinate_cache.h"
#include "analysis/errors.h"
#include "analysis/files.h"
#include "analysis/model_directory.h"
#include "encoder/trained_model.h"
#include "studies/model_commands.h"
#include "studies/options.h"
#include "studies/true_factors.h"

namespace ledvae {

namespace fs = std::filesystem;

int evaluate_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "trained model directory")
      ("split", po::value<std::string>()->default_value("test"), "train, val or test meshes of the model's dataset")
      ("factors", po::value<std::string>()->default_value(""), "factors.csv of a synthetic population (ledvae synth)")
      ("json", po::value<std::string>()->default_value(""), "also write the figures to this JSON file")
      ("device", po::value<std::string>()->default_value("cpu"), "cpu or cuda");
  po::variables_map vm;
  if (!parse_options("evaluate", "--model MODEL_DIR [--split test] [--factors factors.csv]",
                     "Reconstruction error on a split, and (with --factors) the correlation of the codes with the\n"
                     "true per-region factors.", o, args, vm))
    return 0;
  const fs::path dir = vm["model"].as<std::string>();
  const auto model = TrainedModel::load(dir, vm["device"].as<std::string>());
  const std::string part = vm["split"].as<std::string>();
  const SplitSubjects split = model_split(dir, part);
  const CoordinateCache cache(dir / "coordinates.npy");
  std::vector<Vertices> meshes;
  for (long long row : split.cache_rows) meshes.push_back(cache.subject(row));
  const std::vector<std::string>& subjects = split.names;
  if (meshes.size() < 2) throw InputError(dir.string() + ": the " + part + " split has fewer than 2 meshes");
  const Eigen::MatrixXd mu = model->encode(meshes);
  const std::vector<Vertices> decoded = model->generate(mu);
  double error = 0, spread = 0;
  for (size_t m = 0; m < meshes.size(); ++m) {
    error += (decoded[m] - meshes[m]).rowwise().norm().mean();
    spread += (meshes[m] - model->mean_shape()).rowwise().norm().mean();
  }
  error /= meshes.size();
  spread /= meshes.size();
  nlohmann::json j = {{"split", part}, {"meshes", meshes.size()}, {"reconstruction_error", error},
                      {"mean_distance_to_mean_shape", spread}, {"relative_error", error / spread}};
  std::printf("%s split, %zu meshes: mean reconstruction error %.5g (template units), mean distance to the mean "
              "shape %.5g, ratio %.3f\n", part.c_str(), meshes.size(), error, spread, error / spread);
  if (!vm["factors"].as<std::string>().empty()) {
    const TrueFactors truth_table = read_true_factors(vm["factors"].as<std::string>(), subjects);
    const Eigen::MatrixXd& truth = truth_table.values;
    const auto& regions = model->region_names();
    const int kappa = model->kappa();
    std::vector<std::vector<int>> factor_cols(regions.size());
    for (size_t r = 0; r < regions.size(); ++r)
      for (size_t c = 0; c < truth_table.names.size(); ++c)
        if (truth_table.names[c].rfind(regions[r] + "_", 0) == 0) factor_cols[r].push_back(static_cast<int>(c));
    std::printf("%-12s %10s %14s %14s\n", "region", "CCA(own)", "mean|r| own", "mean|r| other");
    nlohmann::json table = nlohmann::json::array();
    double sum_cca = 0, sum_own = 0, sum_other = 0;
    for (size_t r = 0; r < regions.size(); ++r) {
      if (factor_cols[r].empty()) continue;
      const Eigen::MatrixXd z = mu.middleCols(static_cast<Eigen::Index>(r) * kappa, kappa);
      Eigen::MatrixXd own(truth.rows(), static_cast<Eigen::Index>(factor_cols[r].size()));
      for (size_t k = 0; k < factor_cols[r].size(); ++k) own.col(static_cast<Eigen::Index>(k)) = truth.col(factor_cols[r][k]);
      const double cca = canonical_correlations(z, own)[0];
      double own_corr = 0, other_corr = 0;
      int own_n = 0, other_n = 0;
      for (size_t q = 0; q < regions.size(); ++q)
        for (int c : factor_cols[q])
          for (int k = 0; k < kappa; ++k) {
            const double a = std::abs(pearson_correlation(z.col(k), truth.col(c)));
            if (q == r) { own_corr += a; ++own_n; } else { other_corr += a; ++other_n; }
          }
      own_corr /= std::max(1, own_n);
      other_corr /= std::max(1, other_n);
      sum_cca += cca; sum_own += own_corr; sum_other += other_corr;
      std::printf("%-12s %10.3f %14.3f %14.3f\n", regions[r].c_str(), cca, own_corr, other_corr);
      table.push_back({{"region", regions[r]}, {"cca_own", cca}, {"mean_abs_corr_own", own_corr},
                       {"mean_abs_corr_other", other_corr}});
    }
    const double n = static_cast<double>(table.size());
    std::printf("%-12s %10.3f %14.3f %14.3f\n", "mean", sum_cca / n, sum_own / n, sum_other / n);
    j["factors"] = table;
    j["mean_cca_own"] = sum_cca / n;
    j["mean_abs_corr_other"] = sum_other / n;
  }
  if (!vm["json"].as<std::string>().empty())
    write_file_atomically(vm["json"].as<std::string>(), [&](std::ostream& out) { out << write_json_text(j); });
  return 0;
}

}  // namespace ledvae
