#include "analysis/io/landmarks.h"

#include <cmath>
#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "analysis/core/errors.h"
#include "analysis/io/csv.h"
#include "analysis/core/files.h"

namespace ledvae {

namespace {
std::string where(const CsvTable& t, size_t row) { return t.file + ": line " + std::to_string(t.line_numbers[row]); }
}  // namespace

TemplateLandmarks read_template_landmarks(const std::filesystem::path& file, int vertex_count) {
  const CsvTable t = read_csv(file);
  const int name = t.column("name"), vertex = t.column("vertex");
  if (t.rows.empty()) throw InputError(file.string() + ": no landmarks (expected rows name,vertex)");
  TemplateLandmarks out;
  std::set<std::string> seen;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const std::string& n = t.rows[r][static_cast<size_t>(name)];
    if (n.empty()) throw InputError(where(t, r) + ": empty landmark name");
    if (!seen.insert(n).second) throw InputError(where(t, r) + ": landmark '" + n + "' is named twice");
    const double v = t.number(r, vertex);
    if (v != std::floor(v) || v < 0 || v >= vertex_count)
      throw InputError(where(t, r) + ": landmark '" + n + "': vertex " + t.rows[r][static_cast<size_t>(vertex)] +
                       " is not a vertex of the template (0-based, below " + std::to_string(vertex_count) + ")");
    out.names.push_back(n);
    out.vertices.push_back(static_cast<int>(v));
  }
  return out;
}

void write_template_landmarks(const std::filesystem::path& file, const TemplateLandmarks& landmarks) {
  write_file_atomically(file, [&](std::ostream& f) {
    f << "name,vertex\n";
    for (size_t i = 0; i < landmarks.names.size(); ++i) f << csv_escape(landmarks.names[i]) << ',' << landmarks.vertices[i] << '\n';
  });
}

std::map<std::string, ScanLandmarks> read_scan_landmarks(const std::filesystem::path& file) {
  if (file.extension() == ".ljson") return {{"", read_ljson_landmarks(file)}};
  const CsvTable t = read_csv(file);
  const int subject = t.find_column("subject"), name = t.column("name"), x = t.column("x"), y = t.column("y"), z = t.column("z");
  if (t.rows.empty()) throw InputError(file.string() + ": no landmarks (expected rows [subject,]name,x,y,z)");
  std::map<std::string, std::vector<std::pair<std::string, Eigen::RowVector3d>>> by_subject;
  std::map<std::string, std::set<std::string>> seen;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const std::string s = subject < 0 ? "" : t.rows[r][static_cast<size_t>(subject)];
    const std::string& n = t.rows[r][static_cast<size_t>(name)];
    if (n.empty()) throw InputError(where(t, r) + ": empty landmark name");
    if (!seen[s].insert(n).second) throw InputError(where(t, r) + ": landmark '" + n + "' is given twice" + (s.empty() ? "" : " for " + s));
    const Eigen::RowVector3d p(t.number(r, x), t.number(r, y), t.number(r, z));
    if (!p.allFinite()) throw InputError(where(t, r) + ": landmark '" + n + "' has a non-finite coordinate");
    by_subject[s].emplace_back(n, p);
  }
  std::map<std::string, ScanLandmarks> out;
  for (const auto& [s, list] : by_subject) {
    ScanLandmarks& l = out[s];
    l.points.resize(static_cast<Eigen::Index>(list.size()), 3);
    for (size_t i = 0; i < list.size(); ++i) {
      l.names.push_back(list[i].first);
      l.points.row(static_cast<Eigen::Index>(i)) = list[i].second;
    }
  }
  return out;
}

void write_scan_landmarks(const std::filesystem::path& file, const std::string& subject, const ScanLandmarks& landmarks) {
  write_file_atomically(file, [&](std::ostream& f) {
    f.precision(9);
    f << "subject,name,x,y,z\n";
    for (size_t i = 0; i < landmarks.names.size(); ++i) {
      const auto p = landmarks.points.row(static_cast<Eigen::Index>(i));
      f << csv_escape(subject) << ',' << csv_escape(landmarks.names[i]) << ',' << p[0] << ',' << p[1] << ',' << p[2] << '\n';
    }
  });
}

ScanLandmarks read_ljson_landmarks(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot open");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file.string() + ": not JSON (" + e.what() + ")");
  }
  const nlohmann::json* points = nullptr;
  if (j.contains("groups") && j["groups"].is_object() && !j["groups"].empty()) {
    const nlohmann::json& group = j["groups"].begin().value();
    if (group.contains("landmarks") && group["landmarks"].contains("points")) points = &group["landmarks"]["points"];
  }
  if (!points || !points->is_array() || points->empty())
    throw InputError(file.string() + ": no landmarks (expected LJSON groups.<name>.landmarks.points)");
  ScanLandmarks out;
  const size_t n = points->size();
  out.points.resize(static_cast<Eigen::Index>(n), 3);
  for (size_t k = 0; k < n; ++k) {
    const nlohmann::json& p = (*points)[k];
    if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number())
      throw InputError(file.string() + ": landmark " + std::to_string(k + 1) + " is not a 3D point [x, y, z]");
    for (int c = 0; c < 3; ++c) out.points(static_cast<Eigen::Index>(k), c) = p[static_cast<size_t>(c)].get<double>();
    if (!out.points.row(static_cast<Eigen::Index>(k)).allFinite())
      throw InputError(file.string() + ": landmark " + std::to_string(k + 1) + " has a non-finite coordinate");
    out.names.push_back((n == 68 ? "ibug" : "point") + std::to_string(k + 1));
  }
  // menpo's labelled 68-point faces list the points by label (chin, leye, reye, leyebrow, nose, reyebrow,
  // mouth), not in the iBUG order: each label's points, in their order, are these iBUG numbers. leye is the
  // image's left eye, the subject's right (iBUG 37-42), on the side of iBUG 1.
  static const std::map<std::string, std::pair<int, int>> ibug_ranges = {
      {"chin", {1, 17}}, {"jaw", {1, 17}}, {"leyebrow", {18, 22}}, {"reyebrow", {23, 27}}, {"nose", {28, 36}},
      {"leye", {37, 42}}, {"reye", {43, 48}}, {"mouth", {49, 68}}};
  const nlohmann::json& group = j["groups"].begin().value();
  if (n == 68 && group.contains("labels") && group["labels"].is_array() && !group["labels"].empty()) {
    std::vector<std::string> names(n);
    bool recognised = true;
    for (const nlohmann::json& label : group["labels"]) {
      const auto it = label.contains("label") && label["label"].is_string() ? ibug_ranges.find(label["label"].get<std::string>())
                                                                             : ibug_ranges.end();
      if (it == ibug_ranges.end() || !label.contains("mask") || !label["mask"].is_array() ||
          label["mask"].size() != static_cast<size_t>(it->second.second - it->second.first + 1)) {
        recognised = false;
        break;
      }
      int number = it->second.first;
      for (const nlohmann::json& index : label["mask"]) {
        if (!index.is_number_integer() || index.get<long long>() < 0 || index.get<long long>() >= static_cast<long long>(n) ||
            !names[index.get<size_t>()].empty()) {
          recognised = false;
          break;
        }
        names[index.get<size_t>()] = "ibug" + std::to_string(number++);
      }
      if (!recognised) break;
    }
    if (recognised && std::none_of(names.begin(), names.end(), [](const std::string& name) { return name.empty(); })) out.names = names;
  }
  return out;
}

std::string ibug_landmark_group(const std::string& name) {
  if (name.rfind("ibug", 0) != 0 || name.size() < 5 || name.size() > 6) return "other";
  int k = 0;
  for (size_t i = 4; i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9') return "other";
    k = 10 * k + (name[i] - '0');
  }
  if (k < 1 || k > 68 || name[4] == '0') return "other";
  if (k <= 17) return "jaw";
  if (k <= 27) return "brows";
  if (k <= 36) return "nose";
  if (k <= 48) return "eyes";
  return "mouth";
}

LandmarkPairs pair_landmarks(const TemplateLandmarks& on_template, const ScanLandmarks& on_scan) {
  LandmarkPairs pairs;
  std::vector<Eigen::RowVector3d> points;
  for (size_t i = 0; i < on_template.names.size(); ++i)
    for (size_t j = 0; j < on_scan.names.size(); ++j)
      if (on_scan.names[j] == on_template.names[i]) {
        points.push_back(on_scan.points.row(static_cast<Eigen::Index>(j)));
        pairs.template_vertices.push_back(on_template.vertices[i]);
        pairs.names.push_back(on_template.names[i]);
      }
  pairs.scan_points.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (size_t k = 0; k < points.size(); ++k) pairs.scan_points.row(static_cast<Eigen::Index>(k)) = points[k];
  return pairs;
}

}  // namespace ledvae
