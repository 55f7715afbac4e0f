#include "analysis/io/landmarks.h"

#include <cmath>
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
