// What `train` says of a trained encoder's mu on the validation split, with the saved weights: its agreement
// with its target zhat per region (corr, mean |mu - zhat|), and its locality (the off-diagonal share of the
// locality study, short form: analysis/shape/code_locality.h with one natural mode at +-1 sd and two bumps
// per region on 20 validation meshes). Each prints a line and a warning below its bar. Internal to train.
#pragma once
#include <torch/torch.h>

#include <vector>

#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/model_directory.h"
#include "encoder/losses.h"
#include "encoder/network.h"
#include "encoder/trainer.h"

namespace ledvae {

struct ValidationSplit {
  const PreparedModel& model;
  const CoordinateCache& cache;
  const std::vector<long long>& train_rows;  // the natural modes of the locality probe
  const std::vector<long long>& val_rows;
  const torch::Tensor& mean;  // the standardisation, (N, 3)
  const torch::Tensor& std;
  const torch::Device& device;
};

void report_code_agreement(LedVaeNetwork& net, const LossTerms& terms, const ValidationSplit& split, TrainReport& report);
void report_code_locality(LedVaeNetwork& net, int kappa, const ValidationSplit& split, TrainReport& report);

}  // namespace ledvae
