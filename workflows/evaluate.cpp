#include "workflows/evaluate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "analysis/core/errors.h"
#include "analysis/core/parallel.h"
#include "analysis/core/progress.h"
#include "analysis/core/random.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/model_directory.h"
#include "analysis/stats/canonical_correlation.h"
#include "analysis/stats/disentanglement.h"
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

// MIG and DCI over every code and every factor that belongs to a region; DCI also on region blocks.
// Binned mutual information and a held-out fifth need a few dozen subjects: fewer, and none are given.
// (Given the whole dataset, as the disentanglement literature scores a representation.)
void evaluate_disentanglement(const TrainedModel& model, const Eigen::MatrixXd& mu, const TrueFactors& truth, EvaluateResult& result) {
  const std::vector<std::vector<int>> factor_cols = factor_columns_per_region(model.region_names(), truth);
  const int kappa = model.kappa();
  constexpr Eigen::Index kMinimumSubjects = 20;
  if (mu.rows() < kMinimumSubjects) {
    std::fprintf(stderr, "evaluate: MIG and DCI need at least %lld meshes in the split (it has %lld); not computed\n",
                 static_cast<long long>(kMinimumSubjects), static_cast<long long>(mu.rows()));
    return;
  }
  std::vector<int> factor_group, code_group;
  std::vector<Eigen::Index> columns;
  for (size_t r = 0; r < factor_cols.size(); ++r)
    for (int c : factor_cols[r]) columns.push_back(c), factor_group.push_back(static_cast<int>(r));
  Eigen::MatrixXd factors(mu.rows(), static_cast<Eigen::Index>(columns.size()));
  for (size_t k = 0; k < columns.size(); ++k) factors.col(static_cast<Eigen::Index>(k)) = truth.values.col(columns[k]);
  for (Eigen::Index d = 0; d < mu.cols(); ++d) code_group.push_back(static_cast<int>(d / kappa));
  DisentanglementScores scores;
  scores.mig = mutual_information_gap(mu, factors);
  const DciScores latent = dci(mu, factors);
  scores.dci_disentanglement = latent.disentanglement;
  scores.dci_completeness = latent.completeness;
  scores.dci_informativeness = latent.informativeness;
  const BlockDci regions = block_dci(latent.importance, code_group, factor_group);
  scores.region_disentanglement = regions.disentanglement;
  scores.region_completeness = regions.completeness;
  result.disentanglement = scores;
}

// The columns that vary. A constant code column spans nothing once centred, so the canonical correlations of
// the others are those of all; a PCA with more components than its training set's rank has such columns.
Eigen::MatrixXd varying_columns(const Eigen::MatrixXd& z) {
  std::vector<Eigen::Index> kept;
  for (Eigen::Index c = 0; c < z.cols(); ++c)
    if ((z.col(c).array() - z.col(c).mean()).matrix().norm() > 0) kept.push_back(c);
  Eigen::MatrixXd out(z.rows(), static_cast<Eigen::Index>(kept.size()));
  for (size_t k = 0; k < kept.size(); ++k) out.col(static_cast<Eigen::Index>(k)) = z.col(kept[k]);
  return out;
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
    const Eigen::MatrixXd varying = varying_columns(z);
    RegionFactorCarry carry{regions[r], varying.cols() > 0 ? canonical_correlations(varying, own)[0] : 0.0, 0, 0};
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

Eigen::MatrixXd standard_normal_codes(long long rows, int latent, Rng rng) {
  Eigen::MatrixXd z(rows, latent);
  for (long long i = 0; i < rows; ++i)
    for (int j = 0; j < latent; ++j) z(i, j) = rng.normal();
  return z;
}

// Seeded streams of evaluate's random codes, one per use, so that adding one never moves another.
enum class Stream : std::uint64_t { Diversity = 1000, Specificity = 2000, Generation = 3000 };
Rng stream_of(std::uint64_t seed, Stream s, std::uint64_t chunk = 0) { return Rng::stream(seed, static_cast<std::uint64_t>(s) + chunk); }

double mean_vertex_distance(const Vertices& a, const Vertices& b) { return (a - b).rowwise().norm().mean(); }

void evaluate_diversity(const EvaluateOptions& o, const TrainedModel& model, const std::vector<Vertices>& train, EvaluateResult& result) {
  constexpr long long kChunk = 500;
  double total = 0;
  ProgressBar bar("diversity", o.diversity_pairs);
  for (long long done = 0, chunk = 0; done < o.diversity_pairs; done += kChunk, ++chunk) {
    const long long pairs = std::min(kChunk, o.diversity_pairs - done);
    const Eigen::MatrixXd z = standard_normal_codes(2 * pairs, model.latent_size(), stream_of(o.seed, Stream::Diversity, static_cast<std::uint64_t>(chunk)));
    const std::vector<Vertices> meshes = model.generate(z);
    for (long long p = 0; p < pairs; ++p) total += mean_vertex_distance(meshes[static_cast<size_t>(2 * p)], meshes[static_cast<size_t>(2 * p + 1)]);
    bar.advance(pairs);
  }
  bar.finish();
  result.diversity_pairs = o.diversity_pairs;
  result.diversity = o.diversity_pairs > 0 ? total / static_cast<double>(o.diversity_pairs) * result.mm_per_unit : 0;
  // Train-set diversity: the training meshes in a seeded random order, the first half paired with the second.
  std::vector<size_t> order(train.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  Rng rng = stream_of(o.seed, Stream::Diversity, 999999);
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
  const size_t half = order.size() / 2;
  double train_total = 0;
  for (size_t p = 0; p < half; ++p) train_total += mean_vertex_distance(train[order[p]], train[order[p + half]]);
  result.train_diversity_pairs = static_cast<long long>(half);
  result.train_diversity = half ? train_total / static_cast<double>(half) * result.mm_per_unit : 0;
}

void evaluate_specificity(const EvaluateOptions& o, const TrainedModel& model, const std::vector<Vertices>& train, EvaluateResult& result) {
  if (o.specificity_samples <= 0 || train.empty()) return;
  const std::vector<Vertices> samples =
      model.generate(standard_normal_codes(o.specificity_samples, model.latent_size(), stream_of(o.seed, Stream::Specificity)));
  std::vector<double> nearest(samples.size());
  parallel_for(static_cast<long long>(samples.size()), resolve_threads(o.threads), [&](long long s) {
    double best = std::numeric_limits<double>::infinity();
    for (const Vertices& t : train) best = std::min(best, mean_vertex_distance(samples[static_cast<size_t>(s)], t));
    nearest[static_cast<size_t>(s)] = best;
  });
  double total = 0;
  for (double d : nearest) total += d;
  result.specificity_samples = o.specificity_samples;
  result.specificity = total / static_cast<double>(nearest.size()) * result.mm_per_unit;
}

void evaluate_generation(const EvaluateOptions& o, const TrainedModel& model, const std::vector<Vertices>& references, EvaluateResult& result) {
  const std::vector<Vertices> samples =
      model.generate(standard_normal_codes(static_cast<long long>(references.size()), model.latent_size(), stream_of(o.seed, Stream::Generation)));
  GenerationScoreOptions g = o.generation_options;
  g.mm_per_unit = result.mm_per_unit;
  g.unit = result.unit;
  g.seed = o.seed;
  g.threads = o.threads;
  result.generation = score_generation(samples, references, g);
}

}  // namespace

EvaluateResult run_evaluate(const EvaluateOptions& o) {
  if (o.split != "train" && o.split != "val" && o.split != "test") throw UsageError("--split must be train, val or test, not '" + o.split + "'");
  if (o.retest_noise_mm && !(*o.retest_noise_mm >= 0)) throw UsageError("--retest-noise-mm must be non-negative");
  const ModelDirectory dir(o.model_dir);
  const auto model = TrainedModel::load(dir.root(), o.device, o.threads);
  const SplitSubjects split = dir.split(o.split);
  const CoordinateCache cache(dir.coordinates_file());
  std::vector<Vertices> meshes;
  for (long long row : split.cache_rows) meshes.push_back(cache.subject(row));
  if (meshes.size() < 2) throw InputError(dir.root().string() + ": the " + o.split + " split has fewer than 2 meshes");
  if (o.diversity_pairs < 0 || o.specificity_samples < 0) throw UsageError("--diversity-pairs and --specificity-samples must be non-negative");
  const nlohmann::json manifest = dir.read_manifest();
  const DistanceUnit unit = distance_unit(o.mm_per_unit, manifest, o.model_dir.string());
  const Eigen::MatrixXd mu = model->encode(meshes);
  const std::vector<Vertices> decoded = model->generate(mu);
  EvaluateResult result;
  result.split = o.split;
  result.unit = unit.name;
  result.mm_per_unit = unit.mm_per_unit;
  result.meshes = meshes.size();
  std::vector<double> errors;
  for (size_t m = 0; m < meshes.size(); ++m) {
    errors.push_back(mean_vertex_distance(decoded[m], meshes[m]) * unit.mm_per_unit);
    result.mean_distance_to_mean_shape += mean_vertex_distance(meshes[m], model->mean_shape()) * unit.mm_per_unit;
  }
  for (double e : errors) result.reconstruction_error += e;
  result.reconstruction_error /= static_cast<double>(meshes.size());
  result.reconstruction_max = *std::max_element(errors.begin(), errors.end());
  std::sort(errors.begin(), errors.end());
  const size_t half = errors.size() / 2;
  result.reconstruction_median = errors.size() % 2 ? errors[half] : 0.5 * (errors[half - 1] + errors[half]);
  result.mean_distance_to_mean_shape /= static_cast<double>(meshes.size());
  result.relative_error = result.reconstruction_error / result.mean_distance_to_mean_shape;
  std::vector<Vertices> train;
  for (long long row : dir.split("train").cache_rows) train.push_back(cache.subject(row));
  evaluate_diversity(o, *model, train, result);
  evaluate_specificity(o, *model, train, result);
  if (o.generation) evaluate_generation(o, *model, meshes, result);
  if (o.vp) {
    VpOptions vp = o.vp_options;
    vp.seed = o.seed;
    vp.threads = o.threads;
    vp.device = o.device;
    result.vp = variation_predictability(o.model_dir, vp);
  }
  if (!o.factors.empty()) {
    evaluate_factors(*model, mu, read_true_factors(o.factors, split.names), result);
    std::vector<Vertices> every;
    std::vector<std::string> names;
    for (const char* part : {"train", "val", "test"}) {
      const SplitSubjects s = dir.split(part);
      for (long long row : s.cache_rows) every.push_back(cache.subject(row));
      names.insert(names.end(), s.names.begin(), s.names.end());
    }
    evaluate_disentanglement(*model, model->encode(every), read_true_factors(o.factors, names), result);
  }
  if (o.retest_noise_mm) evaluate_retest(o, *model, meshes, mu, manifest, result);
  return result;
}

nlohmann::json evaluation_json(const EvaluateResult& r) {
  nlohmann::json j = {{"split", r.split}, {"unit", r.unit}, {"mm_per_unit", r.mm_per_unit}, {"meshes", r.meshes},
                      {"reconstruction_error", r.reconstruction_error}, {"reconstruction_median", r.reconstruction_median},
                      {"reconstruction_max", r.reconstruction_max}, {"mean_distance_to_mean_shape", r.mean_distance_to_mean_shape},
                      {"relative_error", r.relative_error}, {"diversity", r.diversity}, {"diversity_pairs", r.diversity_pairs},
                      {"train_diversity", r.train_diversity}, {"train_diversity_pairs", r.train_diversity_pairs},
                      {"specificity", r.specificity}, {"specificity_samples", r.specificity_samples}};
  if (r.generation) j["generation"] = generation_scores_json(*r.generation);
  if (r.vp)
    j["vp"] = {{"accuracy", r.vp->accuracy}, {"split_accuracy", r.vp->split_accuracy}, {"chance", r.vp->chance},
               {"latents", r.vp->latents}, {"train_pairs", r.vp->train_pairs}, {"test_pairs", r.vp->test_pairs},
               {"seconds", r.vp->seconds}};
  if (r.disentanglement) {
    const DisentanglementScores& d = *r.disentanglement;
    j["disentanglement"] = {{"mig", d.mig}, {"dci_disentanglement", d.dci_disentanglement}, {"dci_completeness", d.dci_completeness},
                            {"dci_informativeness", d.dci_informativeness}, {"region_dci_disentanglement", d.region_disentanglement},
                            {"region_dci_completeness", d.region_completeness}};
  }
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
