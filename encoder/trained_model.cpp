#include "encoder/trained_model.h"

#include <atomic>
#include <functional>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/io/mesh_io.h"
#include "analysis/shape/eigenprojection_codes.h"
#include "analysis/shape/model_directory.h"
#include "analysis/shape/shape_pca.h"
#include "analysis/core/hash.h"
#include "encoder/model_config.h"
#include "encoder/network.h"
#include "encoder/runtime.h"
#include "encoder/torch_io.h"
#include "encoder/trainer.h"

namespace ledvae {

namespace fs = std::filesystem;

struct TrainedModel::Impl {
  PreparedModel model;
  ModelConfig config;
  LedVaeNetwork net{nullptr};        // undefined for a linear shape model
  std::optional<LinearShapeModel> linear;  // train --arch pca | pca-bundle
  bool gan = false;                        // codes are fitted (TrainedModel::encode)
  torch::Device device{torch::kCPU};
  torch::Tensor mean, std;
  Mesh template_mesh;
  std::string sha;
  std::vector<std::vector<int>> regions;
  torch::Tensor fit_gan_codes(const torch::Tensor& x);  // standardised meshes (B, N, 3) -> z (B, latent)
};

TrainedModel::TrainedModel() : impl_(std::make_unique<Impl>()) {}
TrainedModel::~TrainedModel() = default;

namespace {
std::atomic<long> loads{0};
}  // namespace

long TrainedModel::load_count() { return loads.load(); }

std::unique_ptr<TrainedModel> TrainedModel::load(const fs::path& dir, Device device, int threads) {
  ++loads;
  std::unique_ptr<TrainedModel> m(new TrainedModel());
  Impl& i = *m->impl_;
  i.model = read_prepared_model(dir);
  i.config = model_config_from_manifest(i.model, dir);
  i.sha = verified_template_sha256(dir, i.model.manifest);
  i.template_mesh = i.model.hierarchy.meshes.at(0);
  for (const auto& b : i.model.local_bases) i.regions.push_back(b.vertices);
  const fs::path weights = dir / i.model.manifest.at("training").value("weights", std::string(ModelDirectory::weights_name()));
  if (!fs::exists(weights)) throw InputError(weights.string() + ": no trained weights (run `ledvae train`)");
  if (is_linear_arch(parse_arch(m->arch()))) {
    i.linear = read_linear_shape_model(weights);
    if (i.linear->latent_size() != i.config.shape.latent || i.linear->vertex_count() != i.template_mesh.vertex_count())
      throw InputError(weights.string() + ": the linear model's " + std::to_string(i.linear->latent_size()) + " codes of " +
                       std::to_string(i.linear->vertex_count()) + " vertices do not fit model.json");
    return m;
  }
  configure_torch({device, threads});
  i.device = torch::Device(device == Device::Cuda ? torch::kCUDA : torch::kCPU);
  i.gan = is_gan_arch(parse_arch(m->arch()));
  i.net = LedVaeNetwork(i.model, i.config.shape);
  load_weights(*i.net, weights);
  i.net->to(i.device);
  i.net->eval();
  i.mean = vertices_to_tensor(i.model.mean).to(i.device);
  i.std = vertices_to_tensor(i.model.std).to(i.device);
  return m;
}

namespace {
// Adam on the codes z (rows) with the network frozen, minimising objective(G(z)) (standardised meshes);
// the gradient is multiplied by `mask` (1 x latent) when it is defined. Returns the fitted codes.
torch::Tensor fit_codes_by_adam(LedVaeNetwork& net, torch::Tensor z, const std::function<torch::Tensor(const torch::Tensor&)>& objective,
                                int steps, double rate, const torch::Tensor& mask = torch::Tensor()) {
  torch::AutoGradMode enable_grad(true);  // encode runs under NoGradGuard
  for (auto& parameter : net->parameters()) parameter.set_requires_grad(false);
  z = z.detach().clone().requires_grad_(true);
  torch::optim::Adam adam({z}, torch::optim::AdamOptions(rate));
  for (int step = 0; step < steps; ++step) {
    adam.zero_grad();
    objective(net->generate(z)).backward();
    if (mask.defined()) z.mutable_grad().mul_(mask);
    adam.step();
  }
  return z.detach();
}
}  // namespace

torch::Tensor TrainedModel::Impl::fit_gan_codes(const torch::Tensor& x) {
  // Summed over meshes: each mesh's code gets the gradient of its own mean squared error.
  return fit_codes_by_adam(net, torch::zeros({x.size(0), config.shape.latent}, x.options()),
                           [&](const torch::Tensor& g) { return (g - x).pow(2).mean(torch::IntArrayRef{1, 2}).sum(); },
                           kGanFitSteps, kGanFitRate);
}

Eigen::MatrixXd TrainedModel::encode(const std::vector<Vertices>& meshes, Eigen::MatrixXd* sigma, int batch) const {
  Impl& i = *impl_;
  if (i.config.code_source == CodeSource::Eigenprojection) {
    if (sigma) throw UsageError("an led-ae model's codes are its eigenprojections: no sigma");
    return eigenprojection_codes(i.model, meshes);
  }
  if (i.linear) {
    if (sigma) throw UsageError("a " + arch() + " model has no posterior: no sigma");
    Eigen::MatrixXd shapes(static_cast<Eigen::Index>(meshes.size()), 3 * static_cast<Eigen::Index>(i.template_mesh.vertex_count()));
    for (size_t r = 0; r < meshes.size(); ++r) shapes.row(static_cast<Eigen::Index>(r)) = flatten_vertices(meshes[r]);
    return linear_codes(*i.linear, shapes);
  }
  const int latent = i.config.shape.latent;
  Eigen::MatrixXd mu(static_cast<Eigen::Index>(meshes.size()), latent);
  if (sigma) sigma->resize(mu.rows(), latent);
  torch::NoGradGuard no_grad;
  const int n = i.template_mesh.vertex_count();
  for (size_t first = 0; first < meshes.size(); first += static_cast<size_t>(batch)) {
    const size_t count = std::min(meshes.size() - first, static_cast<size_t>(batch));
    torch::Tensor x = torch::empty({static_cast<int64_t>(count), n, 3});
    for (size_t b = 0; b < count; ++b) x[static_cast<int64_t>(b)] = vertices_to_tensor(meshes[first + b]);
    x = (x.to(i.device) - i.mean) / i.std;
    if (i.gan) {
      if (sigma) throw UsageError("a GAN has no posterior: no sigma");
      mu.middleRows(static_cast<Eigen::Index>(first), static_cast<Eigen::Index>(count)) = tensor_to_matrix(i.fit_gan_codes(x));
      continue;
    }
    auto [m, logvar] = i.net->encode(x);
    mu.middleRows(static_cast<Eigen::Index>(first), static_cast<Eigen::Index>(count)) = tensor_to_matrix(m);
    if (sigma) sigma->middleRows(static_cast<Eigen::Index>(first), static_cast<Eigen::Index>(count)) = tensor_to_matrix(torch::exp(0.5 * logvar));
  }
  return mu;
}

std::vector<Vertices> TrainedModel::generate(const Eigen::MatrixXd& codes, int batch) const {
  Impl& i = *impl_;
  if (codes.cols() != i.config.shape.latent)
    throw InputError("codes have " + std::to_string(codes.cols()) + " columns; the model's latent size is " +
                     std::to_string(i.config.shape.latent));
  std::vector<Vertices> out;
  if (i.linear) {
    const Eigen::MatrixXd shapes = linear_shapes(*i.linear, codes);
    for (Eigen::Index r = 0; r < shapes.rows(); ++r) out.push_back(unflatten_vertices(shapes.row(r)));
    return out;
  }
  torch::NoGradGuard no_grad;
  for (Eigen::Index first = 0; first < codes.rows(); first += batch) {
    const Eigen::Index count = std::min<Eigen::Index>(codes.rows() - first, batch);
    const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> z = codes.middleRows(first, count).cast<float>();
    const torch::Tensor zt = torch::from_blob(const_cast<float*>(z.data()), {count, z.cols()}, torch::kFloat).clone().to(i.device);
    const torch::Tensor x = (i.net->generate(zt) * i.std + i.mean).to(torch::kCPU);
    for (Eigen::Index b = 0; b < count; ++b) out.push_back(tensor_to_vertices(x[b]));
  }
  return out;
}

Eigen::RowVectorXd TrainedModel::fit_vertices(const Eigen::RowVectorXd& start, const std::vector<int>& vertices, const Vertices& targets,
                                              const std::vector<int>& latents, int iterations, double learning_rate) const {
  Impl& i = *impl_;
  const int latent = i.config.shape.latent;
  if (start.size() != latent) throw UsageError("the start code has " + std::to_string(start.size()) + " entries; the model's latent size is " + std::to_string(latent));
  if (vertices.empty() || static_cast<Eigen::Index>(vertices.size()) != targets.rows())
    throw UsageError("direct manipulation needs one target per selected vertex");
  if (iterations < 0 || !(learning_rate > 0)) throw UsageError("direct manipulation: iterations must be non-negative and the learning rate positive");
  if (i.linear) return fit_linear_vertices(*i.linear, start, vertices, targets, latents);
  const int n = i.template_mesh.vertex_count();
  std::vector<int64_t> index;
  for (int v : vertices) {
    if (v < 0 || v >= n) throw UsageError("vertex " + std::to_string(v) + " is not one of the template's " + std::to_string(n));
    index.push_back(v);
  }
  torch::Tensor mask = torch::zeros({1, latent});
  for (int l : latents) {
    if (l < 0 || l >= latent) throw UsageError("latent " + std::to_string(l) + " is out of range");
    mask[0][l] = 1.0;
  }
  const Eigen::Matrix<float, 1, Eigen::Dynamic> z0 = start.cast<float>();
  const torch::Tensor z = torch::from_blob(const_cast<float*>(z0.data()), {1, latent}, torch::kFloat).clone().to(i.device);
  const torch::Tensor selected = torch::tensor(index, torch::kLong).to(i.device);
  const torch::Tensor goal = vertices_to_tensor(targets).to(i.device);
  const torch::Tensor fitted = fit_codes_by_adam(
      i.net, z, [&](const torch::Tensor& g) { return torch::mse_loss((g[0] * i.std + i.mean).index_select(0, selected), goal); },
      iterations, learning_rate, mask.to(i.device));
  return tensor_to_matrix(fitted.to(torch::kCPU).to(torch::kDouble)).row(0);
}

bool TrainedModel::fits_codes() const { return impl_->gan; }
bool TrainedModel::has_sigma() const { return impl_->config.code_source == CodeSource::Encoder && !impl_->linear && !impl_->gan; }
std::string TrainedModel::arch() const { return impl_->config.hyperparameters.value("arch", std::string("led-vae")); }
int TrainedModel::latent_size() const { return impl_->config.shape.latent; }
int TrainedModel::kappa() const { return impl_->model.manifest.at("parameters").at("kappa").get<int>(); }
const std::vector<std::string>& TrainedModel::region_names() const { return impl_->model.region_names; }
const Mesh& TrainedModel::template_mesh() const { return impl_->template_mesh; }
const Vertices& TrainedModel::mean_shape() const { return impl_->model.mean; }
const std::string& TrainedModel::template_sha256() const { return impl_->sha; }
const std::vector<std::vector<int>>& TrainedModel::region_vertices() const { return impl_->regions; }

}  // namespace ledvae
