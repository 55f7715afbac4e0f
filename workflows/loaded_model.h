// A model directory loaded once per command and passed down: its manifest read once, the codes of each
// kind and the trained network each loaded on first use and then shared, so that a command that
// registers, encodes and decodes loads the network once (TrainedModel::load_count counts). Torch-free.
#pragma once
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "encoder/runtime.h"
#include "workflows/shape_coder.h"

namespace ledvae {

class TrainedModel;

class LoadedModel {
 public:
  // InputError naming the file for a directory that is not a prepared model.
  explicit LoadedModel(std::filesystem::path dir, Device device = Device::Cpu, int threads = 0);
  ~LoadedModel();
  LoadedModel(const LoadedModel&) = delete;
  LoadedModel& operator=(const LoadedModel&) = delete;

  const std::filesystem::path& dir() const;
  Device device() const;
  int threads() const;
  const nlohmann::json& manifest() const;  // model.json
  bool trained() const;
  // The network, loaded on first use (InputError as TrainedModel::load for a model that is not trained).
  std::shared_ptr<const TrainedModel> network() const;
  // The coder of one code kind, made on first use; the mu coder shares network().
  const ShapeCoder& coder(CodeKind kind) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ledvae
