// `ledvae train --arch pca | pca-bundle`: the linear shape models (analysis/shape/shape_pca.h) fitted in
// one pass over the training split; writes linear_model/, a one-row train_log.csv (epoch 1: the fit) and
// the training block of model.json, as training a network does. Torch-free.
#pragma once
#include <filesystem>

#include "encoder/trainer.h"

namespace ledvae {

// Training shapes are held in memory (n x 3N doubles); above kMaxFitBytes the first meshes of the split
// that fit are used, as the reference PCA bundle did (a tenth of UHM's training set), and the count is
// recorded in model.json.
constexpr double kMaxFitBytes = 4.0 * (1ull << 30);

TrainReport fit_linear_model(const std::filesystem::path& model_dir, const TrainOptions& options);

}  // namespace ledvae
