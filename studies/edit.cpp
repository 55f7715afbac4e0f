#include "studies/edit.h"

#include "analysis/core/errors.h"
#include "analysis/io/codes.h"
#include "viz/display.h"

namespace ledvae {

namespace fs = std::filesystem;

EditableModel editable_model(const TrainedModel& model, const DragSettings& drag, const DistanceUnit& unit) {
  EditableModel e;
  e.template_mesh = model.template_mesh();
  e.region_names = model.region_names();
  e.region_vertices = model.region_vertices();
  e.kappa = model.kappa();
  e.generate = [&model](const Eigen::VectorXd& z) { return model.generate(z.transpose()).front(); };
  e.fit_vertices = [&model, drag](const Eigen::VectorXd& z, const std::vector<int>& vertices, const Vertices& targets,
                                  const std::vector<int>& latents) -> Eigen::VectorXd {
    return model.fit_vertices(z.transpose(), vertices, targets, latents, drag.iterations, drag.learning_rate).transpose();
  };
  e.mm_per_unit = unit.mm_per_unit;
  e.unit = unit.name;
  return e;
}

namespace {

Eigen::VectorXd starting_code(const EditOptions& o, const TrainedModel& model) {
  if (o.codes.empty()) {
    if (!o.subject.empty()) throw UsageError("--subject needs --codes");
    return Eigen::VectorXd::Zero(model.latent_size());
  }
  const Codes codes = read_codes_csv(o.codes, model.region_names(), model.kappa());
  size_t row = codes.subjects.size();
  if (o.subject.empty()) {
    if (codes.subjects.size() != 1)
      throw UsageError(o.codes.string() + " has " + std::to_string(codes.subjects.size()) + " subjects: choose one with --subject");
    row = 0;
  } else {
    for (size_t r = 0; r < codes.subjects.size(); ++r)
      if (codes.subjects[r] == o.subject) row = r;
    if (row == codes.subjects.size()) throw InputError(o.codes.string() + ": no subject '" + o.subject + "'");
  }
  return codes.mu.row(static_cast<Eigen::Index>(row)).transpose();
}

}  // namespace

void run_edit(const EditOptions& o) {
  require_display();
  const EditorOptions& e = o.editor;
  if (e.width < 320 || e.height < 240 || e.width > 8192 || e.height > 8192)
    throw UsageError("--width must be 320..8192 and --height 240..8192");
  if (!(e.truncation > 0) || !(e.slider_range > 0)) throw UsageError("--truncation and --range must be positive");
  if (!fs::is_directory(e.save_folder)) throw UsageError("--save-to " + e.save_folder.string() + ": not a folder");
  if (o.drag.iterations < 1 || !(o.drag.learning_rate > 0)) throw UsageError("--drag-iterations must be at least 1 and --drag-lr positive");
  const DistanceUnit unit = distance_unit(o.mm_per_unit, ModelDirectory(o.model_dir).read_manifest(), o.model_dir.string());
  const auto model = TrainedModel::load(o.model_dir, o.device, o.threads);
  LatentEditor editor(editable_model(*model, o.drag, unit), starting_code(o, *model), e);
  editor.run();
}

}  // namespace ledvae
