#include "workflows/shape_coder.h"

#include <algorithm>

#include "analysis/core/errors.h"
#include "analysis/shape/eigenprojection_codes.h"
#include "analysis/shape/model_directory.h"
#include "encoder/trained_model.h"

namespace ledvae {


struct ShapeCoder::Impl {
  CodeKind kind = CodeKind::Mu;
  std::shared_ptr<const TrainedModel> trained;  // mu
  PreparedModel prepared;                 // eigenprojection
  std::string sha;
  int threads = 0;
};

ShapeCoder::ShapeCoder() : impl_(std::make_unique<Impl>()) {}
ShapeCoder::~ShapeCoder() = default;

std::unique_ptr<ShapeCoder> ShapeCoder::load(const std::filesystem::path& model_dir, CodeKind kind, Device device, int threads) {
  std::unique_ptr<ShapeCoder> c(new ShapeCoder());
  Impl& i = *c->impl_;
  i.kind = kind;
  i.threads = threads;
  if (kind == CodeKind::Mu) {
    i.trained = TrainedModel::load(model_dir, device, threads);
  } else {
    i.prepared = read_prepared_model(model_dir);
    i.sha = verified_template_sha256(model_dir, i.prepared.manifest);
  }
  return c;
}

std::unique_ptr<ShapeCoder> ShapeCoder::of_network(std::shared_ptr<const TrainedModel> network, int threads) {
  std::unique_ptr<ShapeCoder> c(new ShapeCoder());
  c->impl_->kind = CodeKind::Mu;
  c->impl_->threads = threads;
  c->impl_->trained = std::move(network);
  return c;
}

Eigen::MatrixXd ShapeCoder::encode(const std::vector<Vertices>& meshes, Eigen::MatrixXd* sigma) const {
  if (impl_->trained) return impl_->trained->encode(meshes, sigma);
  if (sigma) throw UsageError("eigenprojection codes have no sigma (--with-sigma needs --codes mu)");
  return eigenprojection_codes(impl_->prepared, meshes, impl_->threads);
}

CodeKind ShapeCoder::kind() const { return impl_->kind; }
bool ShapeCoder::has_sigma() const { return impl_->trained && impl_->trained->has_sigma(); }
bool ShapeCoder::fits_codes() const { return impl_->trained && impl_->trained->fits_codes(); }
int ShapeCoder::latent_size() const {
  return impl_->trained ? impl_->trained->latent_size() : impl_->prepared.manifest.at("latent_size").get<int>();
}
int ShapeCoder::kappa() const {
  return impl_->trained ? impl_->trained->kappa() : impl_->prepared.manifest.at("parameters").at("kappa").get<int>();
}
const std::vector<std::string>& ShapeCoder::region_names() const {
  return impl_->trained ? impl_->trained->region_names() : impl_->prepared.region_names;
}
std::vector<bool> ShapeCoder::vertices_of_regions(const std::vector<std::string>& names) const {
  const PreparedModel& p = impl_->prepared;
  if (p.local_bases.empty()) throw UsageError("region vertices need the model's local eigenbases (eigenprojection codes)");
  std::vector<bool> inside(static_cast<size_t>(mean_shape().rows()), false);
  for (const std::string& name : names) {
    const auto it = std::find(p.region_names.begin(), p.region_names.end(), name);
    if (it == p.region_names.end()) {
      std::string known;
      for (const std::string& n : p.region_names) known += (known.empty() ? "" : ", ") + n;
      throw UsageError("region '" + name + "' is not one of the model's: " + known);
    }
    for (const int v : p.local_bases[static_cast<size_t>(it - p.region_names.begin())].vertices) inside[static_cast<size_t>(v)] = true;
  }
  return inside;
}

const Mesh& ShapeCoder::template_mesh() const {
  return impl_->trained ? impl_->trained->template_mesh() : impl_->prepared.hierarchy.meshes.at(0);
}
const Vertices& ShapeCoder::mean_shape() const { return impl_->trained ? impl_->trained->mean_shape() : impl_->prepared.mean; }
const std::string& ShapeCoder::template_sha256() const { return impl_->trained ? impl_->trained->template_sha256() : impl_->sha; }

}  // namespace ledvae
