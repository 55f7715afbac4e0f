#include "workflows/evaluate.h"

#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/model_directory.h"
#include "analysis/stats/canonical_correlation.h"
#include "encoder/trained_model.h"
#include "workflows/true_factors.h"

namespace ledvae {

namespace {

std::vector<std::vector<int>> factor_columns_per_region(const std::vector<std::string>& regions, const TrueFactors& truth) {
  std::vector<std::vector<int>> columns(regions.size());
  for (size_t r = 0; r < regions.size(); ++r)
    for (size_t c = 0; c < truth.names.size(); ++c)
      if (truth.names[c].rfind(regions[r] + "_", 0) == 0) columns[r].push_back(static_cast<int>(c));
  return columns;
}

void evaluate_factors(const TrainedModel& model, const Eigen::MatrixXd& mu, const TrueFactors& truth_table, EvaluateResult& result) {
  const Eigen::MatrixXd& truth = truth_table.values;
  const auto& regions = model.region_names();
  const int kappa = model.kappa();
  const std::vector<std::vector<int>> factor_cols = factor_columns_per_region(regions, truth_table);
  for (size_t r = 0; r < regions.size(); ++r) {
    if (factor_cols[r].empty()) continue;
    const Eigen::MatrixXd z = mu.middleCols(static_cast<Eigen::Index>(r) * kappa, kappa);
    Eigen::MatrixXd own(truth.rows(), static_cast<Eigen::Index>(factor_cols[r].size()));
    for (size_t k = 0; k < factor_cols[r].size(); ++k) own.col(static_cast<Eigen::Index>(k)) = truth.col(factor_cols[r][k]);
    RegionFactorCarry carry{regions[r], canonical_correlations(z, own)[0], 0, 0};
    int own_n = 0, other_n = 0;
    for (size_t q = 0; q < regions.size(); ++q)
      for (int c : factor_cols[q])
        for (int k = 0; k < kappa; ++k) {
          const double a = std::abs(pearson_correlation(z.col(k), truth.col(c)));
          if (q == r) { carry.mean_abs_corr_own += a; ++own_n; } else { carry.mean_abs_corr_other += a; ++other_n; }
        }
    carry.mean_abs_corr_own /= std::max(1, own_n);
    carry.mean_abs_corr_other /= std::max(1, other_n);
    result.mean_cca_own += carry.cca_own;
    result.mean_abs_corr_own += carry.mean_abs_corr_own;
    result.mean_abs_corr_other += carry.mean_abs_corr_other;
    result.factors.push_back(carry);
  }
  const double n = static_cast<double>(result.factors.size());
  result.mean_cca_own /= n;
  result.mean_abs_corr_own /= n;
  result.mean_abs_corr_other /= n;
}

void evaluate_retest(const EvaluateOptions& o, const TrainedModel& model, const std::vector<Vertices>& meshes,
                     const Eigen::MatrixXd& mu, const nlohmann::json& manifest, EvaluateResult& result) {
  const double noise = *o.retest_noise_mm / resolve_mm_per_unit(o.mm_per_unit, manifest, o.model_dir.string());
  std::vector<Vertices> noisy = meshes;
  for (size_t m = 0; m < noisy.size(); ++m) {
    Rng rng = Rng::stream(o.seed, m);
    for (Eigen::Index i = 0; i < noisy[m].size(); ++i) noisy[m].data()[i] += noise * rng.normal();
  }
  const Eigen::RowVectorXd mean = mu.colwise().mean();
  const Eigen::RowVectorXd sd = ((mu.rowwise() - mean).cwiseAbs2().colwise().sum() / static_cast<double>(mu.rows() - 1)).cwiseSqrt();
  const Eigen::MatrixXd shift = (model.encode(noisy) - mu).cwiseAbs().array().rowwise() / sd.array().max(1e-300);
  result.retest_mean_sd = shift.mean();
  result.retest_max_sd = shift.maxCoeff();
}

}  // namespace

EvaluateResult run_evaluate(const EvaluateOptions& o) {
  const ModelDirectory dir(o.model_dir);
  const auto model = TrainedModel::load(dir.root(), o.device);
  const SplitSubjects split = dir.split(o.split);
  const CoordinateCache cache(dir.coordinates_file());
  std::vector<Vertices> meshes;
  for (long long row : split.cache_rows) meshes.push_back(cache.subject(row));
  if (meshes.size() < 2) throw InputError(dir.root().string() + ": the " + o.split + " split has fewer than 2 meshes");
  const Eigen::MatrixXd mu = model->encode(meshes);
  const std::vector<Vertices> decoded = model->generate(mu);
  EvaluateResult result;
  result.split = o.split;
  result.meshes = meshes.size();
  for (size_t m = 0; m < meshes.size(); ++m) {
    result.reconstruction_error += (decoded[m] - meshes[m]).rowwise().norm().mean();
    result.mean_distance_to_mean_shape += (meshes[m] - model->mean_shape()).rowwise().norm().mean();
  }
  result.reconstruction_error /= static_cast<double>(meshes.size());
  result.mean_distance_to_mean_shape /= static_cast<double>(meshes.size());
  result.relative_error = result.reconstruction_error / result.mean_distance_to_mean_shape;
  if (!o.factors.empty()) evaluate_factors(*model, mu, read_true_factors(o.factors, split.names), result);
  if (o.retest_noise_mm) evaluate_retest(o, *model, meshes, mu, dir.read_manifest(), result);
  return result;
}

nlohmann::json evaluation_json(const EvaluateResult& r) {
  nlohmann::json j = {{"split", r.split}, {"meshes", r.meshes}, {"reconstruction_error", r.reconstruction_error},
                      {"mean_distance_to_mean_shape", r.mean_distance_to_mean_shape}, {"relative_error", r.relative_error}};
  if (r.retest_mean_sd) {
    j["retest_mean_sd"] = *r.retest_mean_sd;
    j["retest_max_sd"] = *r.retest_max_sd;
  }
  if (r.factors.empty()) return j;
  nlohmann::json table = nlohmann::json::array();
  for (const RegionFactorCarry& c : r.factors)
    table.push_back({{"region", c.region}, {"cca_own", c.cca_own}, {"mean_abs_corr_own", c.mean_abs_corr_own},
                     {"mean_abs_corr_other", c.mean_abs_corr_other}});
  j["factors"] = table;
  j["mean_cca_own"] = r.mean_cca_own;
  j["mean_abs_corr_other"] = r.mean_abs_corr_other;
  return j;
}

}  // namespace ledvae
