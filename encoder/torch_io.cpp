#include "encoder/torch_io.h"

#include <map>

#include "analysis/core/errors.h"

namespace ledvae {

torch::Tensor vertices_to_tensor(const Vertices& v) {
  const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> f = v.cast<float>();
  return torch::from_blob(const_cast<float*>(f.data()), {f.rows(), 3}, torch::kFloat).clone();
}

Vertices tensor_to_vertices(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kCPU).to(torch::kDouble).contiguous();
  return Eigen::Map<const Vertices>(c.data_ptr<double>(), c.size(0), 3);
}

Eigen::MatrixXd tensor_to_matrix(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kCPU).to(torch::kDouble).contiguous();
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(c.data_ptr<double>(), c.size(0), c.size(1));
}

void load_weights(torch::nn::Module& module, const std::filesystem::path& path) {
  std::map<std::string, std::vector<int64_t>> expected;
  for (const auto& p : module.named_parameters()) expected[p.key()] = p.value().sizes().vec();
  for (const auto& b : module.named_buffers()) expected[b.key()] = b.value().sizes().vec();
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path.string());
    module.load(archive);
  } catch (const c10::Error& e) {
    throw InputError(path.string() + ": the weights do not match the network described by model.json (" +
                     std::string(e.what_without_backtrace()).substr(0, 200) + ")");
  }
  auto check = [&](const std::string& name, const torch::Tensor& t) {
    const auto it = expected.find(name);
    if (it != expected.end() && it->second != t.sizes().vec())
      throw InputError(path.string() + ": the weights do not match the network described by model.json (" + name +
                       " has shape " + c10::str(t.sizes()) + ", expected " + c10::str(c10::IntArrayRef(it->second)) + ")");
  };
  for (const auto& p : module.named_parameters()) check(p.key(), p.value());
  for (const auto& b : module.named_buffers()) check(b.key(), b.value());
}

}  // namespace ledvae
