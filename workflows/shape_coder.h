// A model directory as an encoder of meshes into per-region codes of one kind:
//   mu:              the trained encoder's posterior mean (needs `ledvae train`);
//   eigenprojection: the standardised local eigenprojections zhat (analysis/shape/eigenprojection_codes.h),
//                    closed form, local by construction; a prepared model suffices.
// Torch-free header; the mu kind loads the trained network (encoder/trained_model.h).
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "analysis/geometry/mesh.h"
#include "analysis/io/codes.h"
#include "encoder/runtime.h"

namespace ledvae {

class TrainedModel;


class ShapeCoder {
 public:
  // InputError naming the file: a model directory that is not prepared, or (mu) not trained, or whose
  // template.ply differs from model.json's checksum.
  static std::unique_ptr<ShapeCoder> load(const std::filesystem::path& model_dir, CodeKind kind, Device device = Device::Cpu,
                                          int threads = 0);
  // The mu coder of a network already loaded (LoadedModel shares it).
  static std::unique_ptr<ShapeCoder> of_network(std::shared_ptr<const TrainedModel> network, int threads = 0);
  ~ShapeCoder();

  // Raw meshes in template correspondence -> codes (M x latent); sigma (mu only) if asked.
  Eigen::MatrixXd encode(const std::vector<Vertices>& meshes, Eigen::MatrixXd* sigma = nullptr) const;
  CodeKind kind() const;
  bool has_sigma() const;  // mu of a variational network
  bool fits_codes() const; // mu of a GAN: fitted by optimisation (TrainedModel::encode)
  int latent_size() const;
  int kappa() const;
  const std::vector<std::string>& region_names() const;
  // Per template vertex: whether it belongs to one of the named regions (their feature vertices). Needs
  // the eigenprojection kind; UsageError naming an unknown region and listing the model's.
  std::vector<bool> vertices_of_regions(const std::vector<std::string>& names) const;
  const Mesh& template_mesh() const;
  const Vertices& mean_shape() const;
  const std::string& template_sha256() const;

 private:
  ShapeCoder();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ledvae
