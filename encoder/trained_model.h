// A trained model directory as a C++ API (torch-free header): load, check the template checksum and the
// weights against model.json, encode raw meshes -> per-region mu (and sigma), generate meshes from codes.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "analysis/geometry/mesh.h"
#include "encoder/runtime.h"

namespace ledvae {

class TrainedModel {
 public:
  // InputError naming the file: not trained, weights that do not fit model.json, template.ply whose
  // SHA-256 differs from model.json's. Configures LibTorch for `device` with `threads` (0: all cores).
  static std::unique_ptr<TrainedModel> load(const std::filesystem::path& model_dir, Device device = Device::Cpu,
                                            int threads = 0);
  // How many networks load() has read in this process: a command loads its model once (LoadedModel).
  static long load_count();
  ~TrainedModel();

  // Raw (un-standardised) meshes in template correspondence -> mu (M x latent); sigma if asked. A GAN has
  // no encoder: its codes are fitted, z = argmin |G(z) - X|^2 in standardised units by kGanFitSteps Adam
  // steps (lr kGanFitRate) from z = 0 (fits_codes()).
  Eigen::MatrixXd encode(const std::vector<Vertices>& meshes, Eigen::MatrixXd* sigma = nullptr, int batch = 64) const;
  // Codes (M x latent) -> raw meshes.
  std::vector<Vertices> generate(const Eigen::MatrixXd& codes, int batch = 64) const;

  // A linear shape model (pca, pca-bundle) solves this exactly instead (the least-norm change of the
  // latents; iterations and learning_rate unused).
  // Direct manipulation (the paper's; 50 Adam steps at lr 0.1 there): Adam on the code from `start`, moving only the entries listed
  // in `latents` (the others' gradients are zeroed, so their Adam moments stay 0), minimising the mean
  // over `vertices` and coordinates of (G(z)[v] - target)^2, raw units, targets one row per vertex.
  Eigen::RowVectorXd fit_vertices(const Eigen::RowVectorXd& start, const std::vector<int>& vertices, const Vertices& targets,
                                  const std::vector<int>& latents, int iterations, double learning_rate) const;

  static constexpr int kGanFitSteps = 300;
  static constexpr double kGanFitRate = 0.05;
  bool fits_codes() const;   // true for a GAN (see encode)
  bool has_sigma() const;    // false for led-ae (its mu is the eigenprojection) and the linear models
  std::string arch() const;  // model.json's training.arch
  int latent_size() const;
  int kappa() const;
  const std::vector<std::string>& region_names() const;
  const Mesh& template_mesh() const;  // with region colours
  const Vertices& mean_shape() const;
  const std::string& template_sha256() const;
  const std::vector<std::vector<int>>& region_vertices() const;

 private:
  TrainedModel();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ledvae
