#include "studies/effect_maps.h"

#include "analysis/core/errors.h"
#include "analysis/io/mesh_io.h"
#include "encoder/trained_model.h"

namespace ledvae {

std::vector<int> model_latent_columns(const TrainedModel& model, const NumericTable& table) {
  std::vector<int> columns;
  for (const std::string& region : model.region_names())
    for (int k = 1; k <= model.kappa(); ++k) {
      const std::string name = region + "_" + std::to_string(k);
      int found = -1;
      for (size_t c = 0; c < table.columns.size(); ++c)
        if (table.columns[c] == name) found = static_cast<int>(c);
      if (found < 0) throw InputError(table.file + ": no column '" + name + "', which the model's latent layout needs");
      columns.push_back(found);
    }
  return columns;
}

std::vector<std::string> vertex_regions(const TrainedModel& model) {
  std::vector<std::string> names(static_cast<size_t>(model.template_mesh().vertex_count()));
  for (size_t r = 0; r < model.region_vertices().size(); ++r)
    for (int v : model.region_vertices()[r]) names[static_cast<size_t>(v)] = model.region_names()[r];
  return names;
}

Eigen::VectorXd normal_displacement(const Vertices& from, const Vertices& to, const Vertices& normals) {
  return ((to - from).array() * normals.array()).rowwise().sum().matrix();
}

void write_displacement_files(const std::filesystem::path& stem, const Mesh& shape, const std::vector<std::string>& regions,
                              const std::vector<NamedField>& fields) {
  PlyWriteOptions o;
  o.scalars = fields;
  write_ply(stem.string() + ".ply", shape, o);
  std::vector<std::string> header = {"vertex", "region"};
  for (const auto& f : fields) header.push_back(f.first);
  std::vector<std::vector<std::string>> rows(regions.size());
  for (size_t v = 0; v < regions.size(); ++v) {
    rows[v] = {std::to_string(v), regions[v]};
    for (const auto& f : fields) rows[v].push_back(format_number(f.second[static_cast<Eigen::Index>(v)]));
  }
  write_csv_table(stem.string() + ".csv", header, rows);
}

}  // namespace ledvae
