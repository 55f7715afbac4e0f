#include "analysis/model_directory.h"

#include "analysis/errors.h"
#include "analysis/files.h"
#include "analysis/mesh_io.h"
#include "analysis/npy.h"

namespace ledvae {

namespace fs = std::filesystem;

std::string write_json_text(const nlohmann::json& j) { return j.dump(2) + "\n"; }

void write_prepared_model(const fs::path& folder, const PreparedModel& m) {
  write_npy_matrix<double>(folder / "mean.npy", m.mean);
  write_npy_matrix<double>(folder / "std.npy", m.std);
  write_npy_matrix<double>(folder / "normals.npy", m.normals);
  for (size_t r = 0; r < m.local_bases.size(); ++r) {
    const LocalEigenbasis& b = m.local_bases[r];
    const fs::path dir = folder / "local_eigenbases" / m.region_names[r];
    fs::create_directories(dir);
    const std::vector<std::int64_t> vertices(b.vertices.begin(), b.vertices.end());
    write_npy<std::int64_t>(dir / "vertices.npy", vertices.data(), {static_cast<std::int64_t>(vertices.size())});
    const std::vector<std::int64_t> selected(b.selected.begin(), b.selected.end());
    write_npy<std::int64_t>(dir / "selected.npy", selected.data(), {static_cast<std::int64_t>(selected.size())});
    write_npy_matrix<double>(dir / "basis.npy", b.basis);
    write_npy_matrix<double>(dir / "mean.npy", b.mean, true);
    write_npy_matrix<double>(dir / "scale.npy", b.scale, true);
    write_npy_matrix<double>(dir / "eigenvalues.npy", b.eigenvalues, true);
  }
  const fs::path h = folder / "hierarchy";
  fs::create_directories(h);
  for (size_t l = 0; l < m.hierarchy.levels.size(); ++l) {
    const HierarchyLevel& level = m.hierarchy.levels[l];
    const std::string s = std::to_string(l);
    PlyWriteOptions ply;
    ply.colours = false;
    ply.double_precision = true;
    write_ply(h / ("level_" + std::to_string(l + 1) + ".ply"), level.mesh, ply);
    const std::vector<std::int64_t> kept(level.kept.begin(), level.kept.end());
    write_npy<std::int64_t>(h / ("down_" + s + ".npy"), kept.data(), {static_cast<std::int64_t>(kept.size())});
    std::vector<std::int64_t> indices;
    std::vector<double> values;
    for (int c = 0; c < level.up.outerSize(); ++c)
      for (Eigen::SparseMatrix<double>::InnerIterator it(level.up, c); it; ++it) {
        indices.push_back(it.row());
        indices.push_back(it.col());
        values.push_back(it.value());
      }
    write_npy<std::int64_t>(h / ("up_" + s + "_indices.npy"), indices.data(), {static_cast<std::int64_t>(values.size()), 2});
    write_npy<double>(h / ("up_" + s + "_values.npy"), values.data(), {static_cast<std::int64_t>(values.size())});
  }
  for (size_t l = 0; l < m.spirals.size(); ++l) {
    const Eigen::Matrix<std::int64_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> s = m.spirals[l].cast<std::int64_t>();
    write_npy<std::int64_t>(h / ("spirals_" + std::to_string(l) + ".npy"), s.data(), {s.rows(), s.cols()});
  }
  write_file_atomically(folder / "model.json", [&](std::ostream& out) { out << write_json_text(m.manifest); });
}

nlohmann::json read_model_manifest(const fs::path& folder) {
  const fs::path file = folder / "model.json";
  if (!fs::is_regular_file(file)) throw InputError(folder.string() + ": not a model directory (no model.json)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file_bytes(file));
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(file.string() + ": malformed JSON: " + e.what());
  }
  if (!j.is_object() || j.value("format", "") != "ledvae-model")
    throw InputError(file.string() + ": not a ledvae model.json");
  if (j.value("format_version", 0) > kModelFormatVersion)
    throw InputError(file.string() + ": format version " + std::to_string(j.value("format_version", 0)) +
                     " is newer than this program understands (" + std::to_string(kModelFormatVersion) + ")");
  return j;
}

PreparedModel read_prepared_model(const fs::path& folder) {
  PreparedModel m;
  m.manifest = read_model_manifest(folder);
  auto matrix = [&](const fs::path& file) { return read_npy_matrix(file); };
  m.mean = matrix(folder / "mean.npy");
  m.std = matrix(folder / "std.npy");
  m.normals = matrix(folder / "normals.npy");
  try {
    for (const auto& region : m.manifest.at("regions")) {
      const std::string name = region.at("name").get<std::string>();
      const fs::path dir = folder / "local_eigenbases" / name;
      LocalEigenbasis b;
      for (auto v : read_npy_integers(dir / "vertices.npy")) b.vertices.push_back(static_cast<int>(v));
      for (auto v : read_npy_integers(dir / "selected.npy")) b.selected.push_back(static_cast<int>(v));
      b.basis = matrix(dir / "basis.npy");
      b.mean = matrix(dir / "mean.npy").col(0);
      b.scale = matrix(dir / "scale.npy").col(0);
      b.eigenvalues = matrix(dir / "eigenvalues.npy").col(0);
      if (b.basis.rows() != static_cast<Eigen::Index>(b.vertices.size()) || b.basis.cols() != b.mean.size() ||
          b.scale.size() != b.mean.size())
        throw InputError(dir.string() + ": array shapes disagree");
      m.region_names.push_back(name);
      m.local_bases.push_back(std::move(b));
    }
    const fs::path h = folder / "hierarchy";
    const int levels = m.manifest.at("hierarchy").at("levels").get<int>();
    m.hierarchy.meshes.push_back(read_mesh(folder / m.manifest.at("template").at("file").get<std::string>()));
    for (int l = 0; l < levels; ++l) {
      const std::string s = std::to_string(l);
      HierarchyLevel level;
      level.mesh = read_mesh(h / ("level_" + std::to_string(l + 1) + ".ply"));
      for (auto v : read_npy_integers(h / ("down_" + s + ".npy"))) level.kept.push_back(static_cast<int>(v));
      const std::vector<std::int64_t> indices = read_npy_integers(h / ("up_" + s + "_indices.npy"));
      const NpyArray values = read_npy(h / ("up_" + s + "_values.npy"));
      if (indices.size() != 2 * values.values.size()) throw InputError(h.string() + ": up_" + s + " arrays disagree");
      std::vector<Eigen::Triplet<double>> entries;
      for (size_t k = 0; k < values.values.size(); ++k)
        entries.emplace_back(static_cast<int>(indices[2 * k]), static_cast<int>(indices[2 * k + 1]), values.values[k]);
      level.up.resize(m.hierarchy.meshes.back().vertex_count(), level.mesh.vertex_count());
      level.up.setFromTriplets(entries.begin(), entries.end());
      m.hierarchy.meshes.push_back(level.mesh);
      m.hierarchy.levels.push_back(std::move(level));
      const Eigen::MatrixXd spirals = read_npy_matrix(h / ("spirals_" + s + ".npy"));
      m.spirals.push_back(spirals.cast<int>());
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError((folder / "model.json").string() + ": " + e.what());
  }
  return m;
}

}  // namespace ledvae
