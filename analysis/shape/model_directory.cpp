#include "analysis/shape/model_directory.h"

#include <algorithm>
#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/hash.h"
#include "analysis/io/csv.h"
#include "analysis/io/mesh_io.h"
#include "analysis/io/npy.h"

namespace ledvae {

namespace fs = std::filesystem;

std::string write_json_text(const nlohmann::json& j) { return j.dump(2) + "\n"; }

std::string ModelDirectory::template_name(const fs::path& source_template) {
  const std::string ext = lower_extension(source_template);
  return "template" + (ext.empty() ? std::string(".ply") : "." + ext);
}

fs::path ModelDirectory::template_file() const {
  const nlohmann::json manifest = read_manifest();
  try {
    return root_ / manifest.at("template").at("file").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(manifest_file().string() + ": " + e.what());
  }
}

bool ModelDirectory::exists() const { return fs::is_regular_file(manifest_file()); }

void ModelDirectory::write_manifest(const nlohmann::json& manifest) const {
  write_file_atomically(manifest_file(), [&](std::ostream& out) { out << write_json_text(manifest); });
}

SplitSubjects ModelDirectory::split(const std::string& part) const {
  const CsvTable table = read_csv(split_file());
  const int subject = table.column("subject"), file = table.find_column("file"), split = table.column("split");
  SplitSubjects s;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const std::string& p = table.rows[r][static_cast<size_t>(split)];
    if (p != "train" && p != "val" && p != "test")
      throw InputError(table.file + ": line " + std::to_string(table.line_numbers[r]) + ": split '" + p + "' (expected train, val or test)");
    if (part != "all" && p != part) continue;
    s.names.push_back(table.rows[r][static_cast<size_t>(subject)]);
    s.files.push_back(file >= 0 ? table.rows[r][static_cast<size_t>(file)] : std::string());
    s.cache_rows.push_back(static_cast<long long>(r));
  }
  return s;
}

void ModelDirectory::write_split(const Dataset& dataset, const std::vector<std::string>& parts) const {
  write_file_atomically(split_file(), [&](std::ostream& out) {
    out << "subject,file,split\n";
    for (size_t i = 0; i < dataset.entries.size(); ++i)
      out << csv_escape(dataset.entries[i].subject) << ',' << csv_escape(dataset.entries[i].relative) << ',' << parts[i] << '\n';
  });
}

void write_prepared_model(const ModelDirectory& folder, const PreparedModel& m) {
  write_npy_matrix<double>(folder.mean_file(), m.mean);
  write_npy_matrix<double>(folder.std_file(), m.std);
  write_npy_matrix<double>(folder.normals_file(), m.normals);
  for (size_t r = 0; r < m.local_bases.size(); ++r) {
    const LocalEigenbasis& b = m.local_bases[r];
    const fs::path dir = folder.local_basis_folder(m.region_names[r]);
    fs::create_directories(dir);
    const std::vector<std::int64_t> vertices(b.vertices.begin(), b.vertices.end());
    write_npy<std::int64_t>(dir / "vertices.npy", vertices.data(), {static_cast<std::int64_t>(vertices.size())});
    const std::vector<std::int64_t> selected(b.selected.begin(), b.selected.end());
    write_npy<std::int64_t>(dir / "selected.npy", selected.data(), {static_cast<std::int64_t>(selected.size())});
    if (channel_count(m.signed_distance) > 1) {
      const std::vector<std::int64_t> channels(b.channels.begin(), b.channels.end());
      write_npy<std::int64_t>(dir / "channels.npy", channels.data(), {static_cast<std::int64_t>(channels.size())});
    }
    write_npy_matrix<double>(dir / "basis.npy", b.basis);
    write_npy_matrix<double>(dir / "mean.npy", b.mean, true);
    write_npy_matrix<double>(dir / "scale.npy", b.scale, true);
    write_npy_matrix<double>(dir / "eigenvalues.npy", b.eigenvalues, true);
  }
  const fs::path h = folder.hierarchy_folder();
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
  folder.write_manifest(m.manifest);
}

nlohmann::json ModelDirectory::read_manifest() const {
  const fs::path file = manifest_file();
  if (!fs::is_regular_file(file)) throw InputError(root_.string() + ": not a model directory (no model.json)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file_bytes(file));
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for a number that overflows
    throw InputError(file.string() + ": malformed JSON: " + e.what());
  }
  if (!j.is_object() || !j.contains("format") || j["format"] != "ledvae-model")
    throw InputError(file.string() + ": not a ledvae model.json");
  const nlohmann::json version = j.value("format_version", nlohmann::json(0));
  if (!version.is_number_integer()) throw InputError(file.string() + ": format_version is not an integer");
  if (version.get<long long>() > kModelFormatVersion)
    throw InputError(file.string() + ": format version " + version.dump() + " is newer than this program understands (" +
                     std::to_string(kModelFormatVersion) + ")");
  return j;
}

double resolve_mm_per_unit(std::optional<double> given, const nlohmann::json& manifest, const std::string& model) {
  double mm = 0;
  if (given) {
    mm = *given;
  } else if (manifest.contains("parameters") && manifest["parameters"].contains("mm_per_unit")) {
    mm = manifest["parameters"]["mm_per_unit"].get<double>();
  } else {
    throw UsageError(model + ": the model does not record its unit (prepare --mm-per-unit); give --mm-per-unit "
                     "(1000 for a template in metres such as FLAME or STAR, 1 for millimetres)");
  }
  if (!(mm > 0)) throw UsageError("--mm-per-unit must be positive");
  return mm;
}

DistanceUnit distance_unit(std::optional<double> given, const nlohmann::json& manifest, const std::string& model) {
  if (!given && !(manifest.contains("parameters") && manifest["parameters"].contains("mm_per_unit"))) return {};
  return {resolve_mm_per_unit(given, manifest, model), "mm"};
}

std::string verified_template_sha256(const ModelDirectory& folder, const nlohmann::json& manifest) {
  const fs::path file = folder.root() / manifest.at("template").at("file").get<std::string>();
  const std::string sha = sha256_hex(read_file_bytes(file));
  const std::string recorded = manifest.at("template").at("sha256").get<std::string>();
  if (sha != recorded)
    throw InputError(file.string() + ": SHA-256 " + sha + " differs from model.json's " + recorded +
                     " (the template was changed after prepare)");
  return sha;
}

namespace {

// Indices read from an array of the directory must address what they index: InputError naming the file.
template <class Indices>
void check_indices(const Indices& indices, long long bound, const fs::path& file, const std::string& what) {
  for (const auto i : indices) {
    const double d = static_cast<double>(i);
    if (!(d >= 0 && d < static_cast<double>(bound) && d == std::floor(d)))
      throw InputError(file.string() + ": index " + std::to_string(d) + " is not one of the " + std::to_string(bound) + " " + what);
  }
}

// A name model.json gives to a file or folder of the directory: no separators, no "." or "..".
std::string directory_entry_name(const nlohmann::json& value, const fs::path& manifest_file, const std::string& field) {
  if (!value.is_string()) throw InputError(manifest_file.string() + ": " + field + " is not a string");
  const std::string name = value.get<std::string>();
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos || name.find('\0') != std::string::npos)
    throw InputError(manifest_file.string() + ": " + field + " '" + name + "' is not a file name inside the model directory");
  return name;
}

}  // namespace

ManifestLayout read_manifest_layout(const nlohmann::json& manifest, const fs::path& manifest_file) {
  ManifestLayout layout;
  try {
    const std::string variant = manifest.at("parameters").value("signed_distance", std::string("norm"));
    try {
      layout.signed_distance = parse_signed_distance(variant);
    } catch (const UsageError&) {
      throw InputError(manifest_file.string() + ": unknown signed_distance '" + variant + "'");
    }
    const nlohmann::json& regions = manifest.at("regions");
    if (!regions.is_array() || regions.empty()) throw InputError(manifest_file.string() + ": regions is not a non-empty list");
    for (const auto& region : regions) {
      layout.regions.push_back(directory_entry_name(region.at("name"), manifest_file, "a region's name"));
      if (std::count(layout.regions.begin(), layout.regions.end(), layout.regions.back()) > 1)
        throw InputError(manifest_file.string() + ": region '" + layout.regions.back() + "' is listed twice");
    }
    const nlohmann::json& levels = manifest.at("hierarchy").at("levels");
    constexpr int kMostLevels = 16;  // each level quarters the vertices: 4^16 is far beyond any mesh
    if (!levels.is_number_integer() || levels.get<long long>() < 0 || levels.get<long long>() > kMostLevels)
      throw InputError(manifest_file.string() + ": hierarchy.levels is not an integer in [0, " + std::to_string(kMostLevels) + "]");
    layout.levels = levels.get<int>();
    layout.template_file = directory_entry_name(manifest.at("template").at("file"), manifest_file, "template.file");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(manifest_file.string() + ": " + e.what());
  }
  return layout;
}

PreparedModel read_prepared_model(const ModelDirectory& folder) {
  PreparedModel m;
  m.manifest = folder.read_manifest();
  auto matrix = [&](const fs::path& file) { return read_npy_matrix(file); };
  m.mean = matrix(folder.mean_file());
  m.std = matrix(folder.std_file());
  m.normals = matrix(folder.normals_file());
  const ManifestLayout layout = read_manifest_layout(m.manifest, folder.manifest_file());
  m.signed_distance = layout.signed_distance;
  const std::string variant = signed_distance_name(layout.signed_distance);
  try {
    const int field_channels = channel_count(m.signed_distance);
    for (const std::string& name : layout.regions) {
      const fs::path dir = folder.local_basis_folder(name);
      LocalEigenbasis b;
      for (auto v : read_npy_integers(dir / "vertices.npy")) b.vertices.push_back(static_cast<int>(v));
      for (auto v : read_npy_integers(dir / "selected.npy")) b.selected.push_back(static_cast<int>(v));
      b.basis = matrix(dir / "basis.npy");
      b.mean = matrix(dir / "mean.npy").col(0);
      b.scale = matrix(dir / "scale.npy").col(0);
      b.eigenvalues = matrix(dir / "eigenvalues.npy").col(0);
      if (field_channels > 1)
        for (auto v : read_npy_integers(dir / "channels.npy")) b.channels.push_back(static_cast<int>(v));
      else
        b.channels.assign(b.selected.size(), 0);
      if (b.channels.size() != b.selected.size() ||
          std::any_of(b.channels.begin(), b.channels.end(), [&](int c) { return c < 0 || c >= field_channels; }))
        throw InputError(dir.string() + ": channels.npy does not match selected.npy and a " +
                         std::to_string(field_channels) + "-channel " + variant + " field");
      if (b.basis.rows() != static_cast<Eigen::Index>(b.vertices.size()) || b.basis.cols() != b.mean.size() ||
          b.scale.size() != b.mean.size())
        throw InputError(dir.string() + ": array shapes disagree");
      check_indices(b.vertices, m.mean.rows(), dir / "vertices.npy", "template vertices");
      m.region_names.push_back(name);
      m.local_bases.push_back(std::move(b));
    }
    const fs::path h = folder.hierarchy_folder();
    const int levels = layout.levels;
    m.hierarchy.meshes.push_back(read_mesh(folder.root() / layout.template_file));
    if (m.hierarchy.meshes[0].vertex_count() != m.mean.rows() || m.std.rows() != m.mean.rows() || m.normals.rows() != m.mean.rows())
      throw InputError(folder.root().string() + ": the template, mean.npy, std.npy and normals.npy disagree on the vertex count");
    for (int l = 0; l < levels; ++l) {
      const std::string s = std::to_string(l);
      HierarchyLevel level;
      level.mesh = read_mesh(h / ("level_" + std::to_string(l + 1) + ".ply"));
      const long long finer = m.hierarchy.meshes.back().vertex_count(), coarser = level.mesh.vertex_count();
      const std::vector<std::int64_t> kept = read_npy_integers(h / ("down_" + s + ".npy"));
      check_indices(kept, finer, h / ("down_" + s + ".npy"), "vertices of the finer level");
      for (auto v : kept) level.kept.push_back(static_cast<int>(v));
      const std::vector<std::int64_t> indices = read_npy_integers(h / ("up_" + s + "_indices.npy"));
      const NpyArray values = read_npy(h / ("up_" + s + "_values.npy"));
      if (indices.size() != 2 * values.values.size()) throw InputError(h.string() + ": up_" + s + " arrays disagree");
      for (size_t k = 0; k < values.values.size(); ++k)
        if (indices[2 * k] < 0 || indices[2 * k] >= finer || indices[2 * k + 1] < 0 || indices[2 * k + 1] >= coarser)
          throw InputError((h / ("up_" + s + "_indices.npy")).string() + ": entry " + std::to_string(k) + " outside the " +
                           std::to_string(finer) + " x " + std::to_string(coarser) + " up-sampling matrix");
      std::vector<Eigen::Triplet<double>> entries;
      for (size_t k = 0; k < values.values.size(); ++k)
        entries.emplace_back(static_cast<int>(indices[2 * k]), static_cast<int>(indices[2 * k + 1]), values.values[k]);
      level.up.resize(m.hierarchy.meshes.back().vertex_count(), level.mesh.vertex_count());
      level.up.setFromTriplets(entries.begin(), entries.end());
      m.hierarchy.meshes.push_back(level.mesh);
      m.hierarchy.levels.push_back(std::move(level));
      const Eigen::MatrixXd spirals = read_npy_matrix(h / ("spirals_" + s + ".npy"));
      const long long level_vertices = m.hierarchy.meshes[static_cast<size_t>(l)].vertex_count();
      if (spirals.rows() != level_vertices || spirals.cols() < 1)
        throw InputError((h / ("spirals_" + s + ".npy")).string() + ": " + std::to_string(spirals.rows()) + " spirals for " +
                         std::to_string(level_vertices) + " vertices");
      check_indices(std::vector<double>(spirals.data(), spirals.data() + spirals.size()), level_vertices,
                    h / ("spirals_" + s + ".npy"), "vertices of its level");
      m.spirals.push_back(spirals.cast<int>());
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(folder.manifest_file().string() + ": " + e.what());
  }
  return m;
}

AlignMode model_alignment(const nlohmann::json& manifest) {
  const nlohmann::json parameters = manifest.value("parameters", nlohmann::json::object());
  return parameters.value("align_training", std::string("none")) == "procrustes" ? AlignMode::Rigid : AlignMode::None;
}

std::optional<AlignMode> parse_align_option(const std::string& text) {
  if (text == "model") return std::nullopt;
  return parse_align_mode(text);
}

AlignMode resolve_alignment(const std::optional<AlignMode>& asked, const nlohmann::json& manifest) {
  return asked ? *asked : model_alignment(manifest);
}

}  // namespace ledvae
