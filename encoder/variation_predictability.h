// Variation predictability (VP; Zhu et al. 2020, as the paper uses it): pairs of codes z1 ~ N(0, I)
// and z2 = z1 with one latent k redrawn from N(0, 1); a fresh spiral encoder of the model's architecture
// (its spirals and pooling, Linear to one logit per latent; xavier weights, zero biases) learns k from
// G(z1) - G(z2) in standardised coordinates (cross-entropy, Adam, batches of 32, the last partial batch
// dropped); VP = its top-1 accuracy on the held-out pairs, averaged over re-splits of one generated set.
// Chance is 1 / latents. Memory: pairs x vertices x 3 floats (10,000 pairs of FLAME's 5,023: 0.6 GB).
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <vector>

#include "analysis/geometry/mesh.h"
#include "analysis/shape/model_directory.h"
#include "encoder/runtime.h"

namespace ledvae {

struct VpOptions {
  // The paper's protocol: 10,000 pairs, 10 % to train on, 5 epochs, lr 1e-4, 3 splits, the accuracy
  // after the last epoch.
  int pairs = 10000;
  double train_share = 0.1;
  int epochs = 5;
  double learning_rate = 1e-4;
  int batch = 32;
  int splits = 3;
  // The authors' code instead keeps the best test accuracy over the epochs it evaluates (those with
  // (e + 1) mod (epochs / 10) != 0: its inverted condition). Its accuracy divides by batches - 1, which
  // inflates by n/(n-1); that bug is left out here.
  bool best_of_evaluated_epochs = false;
  std::uint64_t seed = 1;
  int threads = 0;
  Device device = Device::Cpu;
  bool progress = true;
  static VpOptions code_protocol();  // 100 epochs, 1 % to train on, best of the evaluated epochs
};

struct VpResult {
  std::vector<double> split_accuracy;  // 0..1
  double accuracy = 0, chance = 0;
  int latents = 0, train_pairs = 0, test_pairs = 0;
  double seconds = 0;
};

// Codes (M x latents) -> raw meshes in the model's template correspondence.
using CodeGenerator = std::function<std::vector<Vertices>(const Eigen::MatrixXd& codes)>;

// `model` gives the classifier's spirals and pooling and the standardisation (its std), `channels` its widths.
VpResult variation_predictability(const PreparedModel& model, const std::vector<int>& channels, int latents,
                                  const CodeGenerator& generate, const VpOptions& options);
// A trained model directory: its generator, its encoder's channels.
VpResult variation_predictability(const std::filesystem::path& model_dir, const VpOptions& options);

}  // namespace ledvae
