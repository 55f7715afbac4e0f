#include "workflows/loaded_model.h"

#include <mutex>

#include "analysis/shape/model_directory.h"
#include "encoder/trained_model.h"

namespace ledvae {

struct LoadedModel::Impl {
  std::filesystem::path dir;
  Device device = Device::Cpu;
  int threads = 0;
  nlohmann::json manifest;
  bool trained = false;
  mutable std::mutex mutex;  // first uses from several threads (the Python module releases the GIL)
  mutable std::shared_ptr<const TrainedModel> network;
  mutable std::unique_ptr<ShapeCoder> eigenprojections, mu;
};

LoadedModel::LoadedModel(std::filesystem::path dir, Device device, int threads) : impl_(std::make_unique<Impl>()) {
  impl_->dir = std::move(dir);
  impl_->device = device;
  impl_->threads = threads;
  const ModelDirectory directory(impl_->dir);
  impl_->manifest = directory.read_manifest();
  impl_->trained = directory.is_trained();
}

LoadedModel::~LoadedModel() = default;

const std::filesystem::path& LoadedModel::dir() const { return impl_->dir; }
Device LoadedModel::device() const { return impl_->device; }
int LoadedModel::threads() const { return impl_->threads; }
const nlohmann::json& LoadedModel::manifest() const { return impl_->manifest; }
bool LoadedModel::trained() const { return impl_->trained; }

std::shared_ptr<const TrainedModel> LoadedModel::network() const {
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  if (!impl_->network) impl_->network = TrainedModel::load(impl_->dir, impl_->device, impl_->threads);
  return impl_->network;
}

const ShapeCoder& LoadedModel::coder(CodeKind kind) const {
  if (kind == CodeKind::Mu) {
    const std::shared_ptr<const TrainedModel> net = network();
    const std::lock_guard<std::mutex> lock(impl_->mutex);
    if (!impl_->mu) impl_->mu = ShapeCoder::of_network(net, impl_->threads);
    return *impl_->mu;
  }
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  if (!impl_->eigenprojections) impl_->eigenprojections = ShapeCoder::load(impl_->dir, kind, impl_->device, impl_->threads);
  return *impl_->eigenprojections;
}

}  // namespace ledvae
