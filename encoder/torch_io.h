// Conversions between the torch-free world (Eigen, files) and tensors, and atomic torch serialisation.
#pragma once
#include <torch/torch.h>

#include <filesystem>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/geometry/mesh.h"

namespace ledvae {

torch::Tensor vertices_to_tensor(const Vertices& v);  // (N, 3) float
Vertices tensor_to_vertices(const torch::Tensor& t);  // from (N, 3)
Eigen::MatrixXd tensor_to_matrix(const torch::Tensor& t);  // from (R, C), any device and floating type

// Saves a module (or optimiser) through a temporary file and a rename.
template <typename Saveable>
void save_atomically(const Saveable& object, const std::filesystem::path& path) {
  torch::serialize::OutputArchive archive;
  object.save(archive);
  replace_file_atomically(path, [&](const std::filesystem::path& tmp) {
    try {
      archive.save_to(tmp.string());
    } catch (const c10::Error& e) {  // a full disk or the file-size limit; torch's message names only the archive
      throw InputError(path.string() + ": write failed (" + e.what_without_backtrace() + "); nothing was written in its place");
    }
  });
}

// Loads weights saved by save_atomically into a module built from model.json, checking that every
// parameter and buffer keeps its shape (torch's load does not); InputError naming the file otherwise.
void load_weights(torch::nn::Module& module, const std::filesystem::path& path);

}  // namespace ledvae
