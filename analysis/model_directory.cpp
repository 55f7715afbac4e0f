#include "analysis/model_directory.h"

#include "analysis/errors.h"
#include "analysis/files.h"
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
  } catch (const nlohmann::json::exception& e) {
    throw InputError((folder / "model.json").string() + ": " + e.what());
  }
  return m;
}

}  // namespace ledvae
