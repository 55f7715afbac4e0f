#include "encoder/training_checkpoint.h"

#include <cstdio>

#include "analysis/core/files.h"
#include "analysis/shape/model_directory.h"
#include "encoder/torch_io.h"

namespace ledvae {

namespace fs = std::filesystem;

nlohmann::json log_json(const std::vector<EpochLog>& rows) {
  nlohmann::json j = nlohmann::json::array();
  for (const EpochLog& e : rows)
    j.push_back({e.epoch, e.train_total, e.train_reconstruction, e.train_kl, e.train_laplacian, e.train_le_encoder,
                 e.train_le_generator, e.val_total, e.val_reconstruction, e.seconds, e.lr, e.val_vertex_error,
                 e.val_relative_error, e.train_model_term, e.train_critic});
  return j;
}

std::vector<EpochLog> log_from_json(const nlohmann::json& j) {
  std::vector<EpochLog> rows;
  for (const auto& r : j) {
    EpochLog e;
    e.epoch = r[0];
    e.train_total = r[1]; e.train_reconstruction = r[2]; e.train_kl = r[3]; e.train_laplacian = r[4];
    e.train_le_encoder = r[5]; e.train_le_generator = r[6]; e.val_total = r[7]; e.val_reconstruction = r[8];
    e.seconds = r[9];
    e.lr = r.size() > 10 ? r[10].get<double>() : 0.0;  // checkpoints before the lr column
    e.val_vertex_error = r.size() > 12 ? r[11].get<double>() : 0.0;  // before the vertex error columns
    e.val_relative_error = r.size() > 12 ? r[12].get<double>() : 0.0;
    e.train_model_term = r.size() > 13 ? r[13].get<double>() : 0.0;  // before the model term
    e.train_critic = r.size() > 14 ? r[14].get<double>() : 0.0;
    rows.push_back(e);
  }
  return rows;
}

WeightSnapshot snapshot_weights(torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  WeightSnapshot weights;
  for (const torch::Tensor& p : module.parameters()) weights.push_back(p.detach().clone());
  for (const torch::Tensor& b : module.buffers()) weights.push_back(b.detach().clone());
  return weights;
}

void restore_weights(torch::nn::Module& module, const WeightSnapshot& weights) {
  torch::NoGradGuard no_grad;
  size_t i = 0;
  for (torch::Tensor& p : module.parameters()) p.copy_(weights.at(i++));
  for (torch::Tensor& b : module.buffers()) b.copy_(weights.at(i++));
}

void save_weights(torch::nn::Module& module, const WeightSnapshot& weights, const fs::path& file) {
  const WeightSnapshot current = snapshot_weights(module);
  restore_weights(module, weights);
  save_atomically(module, file);
  restore_weights(module, current);
}

void save_checkpoint(const fs::path& model_dir, LedVaeNetwork& net, const torch::optim::Optimizer& optimiser,
                     const torch::optim::Optimizer* critic_optimiser, const nlohmann::json& hyper, int epoch,
                     const std::vector<EpochLog>& log, const WeightSnapshot& best) {
  StagedDirectory staged(ModelDirectory(model_dir).checkpoint_folder(), true);
  save_atomically(*net, ModelDirectory::checkpoint_weights(staged.path()));
  save_atomically(optimiser, ModelDirectory::checkpoint_optimiser(staged.path()));
  if (critic_optimiser) save_atomically(*critic_optimiser, ModelDirectory::checkpoint_critic_optimiser(staged.path()));
  if (!best.empty()) save_weights(*net, best, ModelDirectory::checkpoint_best_weights(staged.path()));
  nlohmann::json state = {{"epoch", epoch}, {"hyperparameters", hyper}, {"log", log_json(log)},
                          {"note", "the random state is a function of (seed, epoch, iteration): nothing else to save"}};
  write_file_atomically(ModelDirectory::checkpoint_state(staged.path()), [&](std::ostream& o) { o << write_json_text(state); });
  staged.commit();
}

std::string divergence_message(const fs::path& model_dir, int epoch, int iteration, int iterations, const StepLosses& l,
                               int last_checkpoint, double lr) {
  char text[512];
  std::snprintf(text, sizeof text,
                "training diverged at epoch %d, iteration %d of %d: loss %g (reconstruction %g, KL %g, Laplacian %g, "
                "LE encoder %g, LE generator %g). Nothing of this epoch was saved; ",
                epoch, iteration, iterations, l.total.item<double>(), l.reconstruction.item<double>(), l.kl.item<double>(),
                l.laplacian.item<double>(), l.le_encoder.item<double>(), l.le_generator.item<double>());
  std::string m = model_dir.string() + ": " + text;
  if (last_checkpoint > 0) {
    m += "the checkpoint holds epoch " + std::to_string(last_checkpoint) + "";
  } else {
    m += "no checkpoint was written yet";
  }
  char advice[96];
  std::snprintf(advice, sizeof advice, "; train again with a smaller --lr (this run: %g)", lr);
  return m + advice;
}

}  // namespace ledvae
