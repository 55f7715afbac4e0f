#include "encoder/linear_training.h"

#include <chrono>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/progress.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/model_directory.h"
#include "analysis/shape/shape_pca.h"
#include "encoder/model_config.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

Eigen::MatrixXd flattened_rows(const CoordinateCache& cache, const std::vector<long long>& rows, size_t count, const std::string& label) {
  const Eigen::Index n = cache.vertex_count();
  Eigen::MatrixXd shapes(static_cast<Eigen::Index>(count), 3 * n);
  ProgressBar progress(label, static_cast<long long>(count));
  for (size_t i = 0; i < count; ++i) {
    const float* data = cache.subject_data(rows[i]);
    for (Eigen::Index j = 0; j < 3 * n; ++j) shapes(static_cast<Eigen::Index>(i), j) = data[j];
    progress.advance();
  }
  progress.finish();
  return shapes;
}

struct FitScores {
  double reconstruction = 0, vertex_error = 0, distance_to_mean = 0;
};

// The reference reconstruction loss (mean squared standardised error), and per-mesh mean vertex distances
// of the reconstruction and of the mean shape, averaged over meshes.
FitScores score_reconstruction(const LinearShapeModel& m, const Eigen::MatrixXd& shapes, const PreparedModel& model) {
  FitScores s;
  if (shapes.rows() == 0) return s;
  const Eigen::MatrixXd rebuilt = linear_shapes(m, linear_codes(m, shapes));
  const Eigen::RowVectorXd mean = flatten_vertices(model.mean), std = flatten_vertices(model.std);
  const Eigen::Index n = shapes.cols() / 3;
  for (Eigen::Index i = 0; i < shapes.rows(); ++i) {
    const Eigen::RowVectorXd error = rebuilt.row(i) - shapes.row(i), offset = shapes.row(i) - mean;
    s.reconstruction += error.cwiseQuotient(std).squaredNorm() / static_cast<double>(shapes.cols());
    double e = 0, d = 0;
    for (Eigen::Index v = 0; v < n; ++v) {
      e += error.segment(3 * v, 3).norm();
      d += offset.segment(3 * v, 3).norm();
    }
    s.vertex_error += e / static_cast<double>(n);
    s.distance_to_mean += d / static_cast<double>(n);
  }
  const double rows = static_cast<double>(shapes.rows());
  s.reconstruction /= rows;
  s.vertex_error /= rows;
  s.distance_to_mean /= rows;
  return s;
}

// The standardised loss of predicting the mean shape, the baseline every trained model is held to.
double mean_shape_loss(const Eigen::MatrixXd& shapes, const PreparedModel& model) {
  if (shapes.rows() == 0) return 0;
  const Eigen::RowVectorXd mean = flatten_vertices(model.mean), std = flatten_vertices(model.std);
  double loss = 0;
  for (Eigen::Index i = 0; i < shapes.rows(); ++i) loss += (shapes.row(i) - mean).cwiseQuotient(std).squaredNorm() / static_cast<double>(shapes.cols());
  return loss / static_cast<double>(shapes.rows());
}

}  // namespace

TrainReport fit_linear_model(const fs::path& model_dir, const TrainOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const DestinationLock lock(model_dir);
  const ModelDirectory dir(model_dir);
  const PreparedModel model = read_prepared_model(dir);
  const ModelConfig config = resolve_model_config(model, o);
  if (o.resume) std::fprintf(stderr, "a linear model is fitted in one pass: --resume fits it again\n");
  const std::vector<long long> train = dir.split("train").cache_rows, val = dir.split("val").cache_rows;
  const CoordinateCache cache(dir.coordinates_file());
  const double bytes_per_mesh = 3.0 * cache.vertex_count() * sizeof(double);
  const size_t fitted = std::min(train.size(), static_cast<size_t>(std::max(2.0, std::floor(kMaxFitBytes / bytes_per_mesh))));
  if (fitted < train.size())
    std::fprintf(stderr, "note: %zu training meshes do not fit in %.0f GiB; the model is fitted on the first %zu\n", train.size(),
                 kMaxFitBytes / (1ull << 30), fitted);
  const Eigen::MatrixXd shapes = flattened_rows(cache, train, fitted, "reading training meshes");
  const int kappa = model.manifest.at("parameters").at("kappa").get<int>();
  std::vector<std::vector<int>> regions;
  for (const LocalEigenbasis& b : model.local_bases) regions.push_back(b.vertices);
  const LinearShapeModel fit = o.arch == Arch::Pca ? fit_global_pca(shapes, config.shape.latent) : fit_pca_bundle(shapes, regions, kappa);
  if (!fit.basis.allFinite() || !fit.variances.allFinite())
    throw DivergedError(model_dir.string() + ": the PCA of the training meshes is not finite; nothing was written");

  const Eigen::MatrixXd val_shapes = flattened_rows(cache, val, val.size(), "scoring validation meshes");
  const FitScores train_scores = score_reconstruction(fit, shapes, model), val_scores = score_reconstruction(fit, val_shapes, model);
  EpochLog row;
  row.epoch = 1;
  row.train_total = row.train_reconstruction = train_scores.reconstruction;
  row.val_total = row.val_reconstruction = val_scores.reconstruction;
  row.val_vertex_error = val_scores.vertex_error;
  row.val_relative_error = val_scores.distance_to_mean > 0 ? val_scores.vertex_error / val_scores.distance_to_mean : 0;

  StagedDirectory staged(dir.linear_model_folder(), true);
  write_linear_shape_model(staged.path(), fit);
  staged.commit();
  TrainReport report;
  report.train_meshes = static_cast<int>(train.size());
  report.val_meshes = static_cast<int>(val.size());
  report.iterations_per_epoch = 1;
  report.last_epoch = report.best_epoch = 1;
  report.mean_shape_baseline = mean_shape_loss(val_shapes, model);
  report.best_val_reconstruction = row.val_reconstruction;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  row.seconds = report.seconds;
  report.epochs = {row};
  write_train_log(dir.train_log_file(), report.epochs);
  nlohmann::json manifest = dir.read_manifest();
  manifest["training"] = training_block(config.hyperparameters, report, o, ModelDirectory::linear_model_name());
  manifest["training"]["fitted_meshes"] = fitted;
  dir.write_manifest(manifest);
  std::fprintf(stderr, "%s fitted on %zu meshes: %d components%s, validation vertex error %.3f of the distance to the mean\n",
               arch_name(o.arch), fitted, fit.latent_size(), o.arch == Arch::PcaBundle ? " (kappa per region)" : "",
               row.val_relative_error);
  return report;
}

}  // namespace ledvae
