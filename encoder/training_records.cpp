// What a training run records without torch: train_log.csv, model.json's training block, the learning-rate
// schedule, early stopping and the stop reasons' names (declared in trainer.h).
#include <cmath>

#include <nlohmann/json.hpp>

#include "analysis/core/enum_names.h"
#include "analysis/core/files.h"
#include "analysis/shape/model_directory.h"
#include "encoder/trainer.h"

namespace ledvae {

namespace fs = std::filesystem;

void write_train_log(const fs::path& file, const std::vector<EpochLog>& rows) {
  write_file_atomically(file, [&](std::ostream& out) {
    out << "epoch,train_total,train_reconstruction,train_kl,train_laplacian,train_le_encoder,train_le_generator,"
           "val_total,val_reconstruction,seconds,lr,val_vertex_error,val_relative_error,train_model_term,train_critic\n";
    out.precision(9);
    for (const EpochLog& e : rows)
      out << e.epoch << ',' << e.train_total << ',' << e.train_reconstruction << ',' << e.train_kl << ','
          << e.train_laplacian << ',' << e.train_le_encoder << ',' << e.train_le_generator << ',' << e.val_total << ','
          << e.val_reconstruction << ',' << e.seconds << ',' << e.lr << ',' << e.val_vertex_error << ','
          << e.val_relative_error << ',' << e.train_model_term << ',' << e.train_critic << '\n';
  });
}

nlohmann::json training_block(const nlohmann::json& hyperparameters, const TrainReport& report, const TrainOptions& o,
                              const std::string& weights) {
  nlohmann::json t = hyperparameters;
  t["epochs_completed"] = report.last_epoch;
  t["weights_epoch"] = report.best_epoch;
  t["stopped_by"] = stop_reason_name(report.stopped_by);
  t["preset"] = o.preset == TrainPreset::Reference ? "reference" : "default";
  t["mean_shape_baseline"] = report.mean_shape_baseline;
  t["val_reconstruction"] = report.best_val_reconstruction;
  if (o.max_minutes) t["max_minutes"] = *o.max_minutes;
  t["world_size"] = o.world.size;  // data-parallel ranks (the weights do not depend on it: trainer.h)
  if (!report.val_code_agreement.empty()) {
    nlohmann::json agreement = nlohmann::json::object();
    for (const auto& [region, values] : report.val_code_agreement)
      agreement[region] = {{"correlation", values.first}, {"mean_abs_difference", values.second}};
    t["val_code_agreement"] = agreement;
  }
  if (report.val_mu_locality) {
    const CodeLocalityReport& l = *report.val_mu_locality;
    t["val_mu_locality"] = {{"off_diagonal_share", l.off_diagonal_share}, {"largest_leak", l.largest_leak},
                            {"largest_leak_from", l.leak_from}, {"largest_leak_to", l.leak_to}};
  }
  t["weights"] = weights;
  t["log"] = ModelDirectory::train_log_name();
  t["command"] = o.command_line;
  return t;
}

double scheduled_learning_rate(const TrainOptions& o, int epoch, int iteration, int iterations_per_epoch) {
  double lr = o.lr_decay_every > 0 ? o.lr * std::pow(o.lr_decay_factor, (epoch - 1) / o.lr_decay_every) : o.lr;
  const long long warmup = static_cast<long long>(o.warmup_epochs) * iterations_per_epoch;
  const long long global = static_cast<long long>(epoch - 1) * iterations_per_epoch + iteration;
  if (warmup > 0 && global < warmup) lr *= static_cast<double>(global + 1) / static_cast<double>(warmup);
  return lr;
}

bool EarlyStopping::update(int epoch, double val_loss) {
  if (best_epoch_ > 0 && !(val_loss < best_loss_ - 1e-3 * std::abs(best_loss_))) return false;
  best_epoch_ = epoch;
  best_loss_ = val_loss;
  return true;
}

const char* stop_reason_name(StopReason reason) {
  static constexpr EnumName<StopReason> names[] = {
      {StopReason::Epochs, "epochs"}, {StopReason::EarlyStopping, "early-stopping"}, {StopReason::TimeBudget, "max-minutes"}};
  return enum_name(names, reason);
}

}  // namespace ledvae
