#include "analysis/shape/dataset.h"

#include <algorithm>
#include <set>
#include <sstream>

#include "analysis/io/csv.h"
#include "analysis/core/enum_names.h"
#include "analysis/core/errors.h"
#include "analysis/io/mesh_io.h"

namespace ledvae {

namespace fs = std::filesystem;

Dataset list_mesh_folder(const fs::path& folder, bool raw_scans) {
  if (!fs::is_directory(folder)) throw InputError(folder.string() + ": no such data folder");
  Dataset d;
  d.source = folder;
  std::vector<std::string> relative;
  for (const auto& item : fs::recursive_directory_iterator(folder, fs::directory_options::follow_directory_symlink)) {
    if (!item.is_regular_file() || !(raw_scans ? is_scan_file(item.path()) : is_mesh_file(item.path()))) continue;
    const std::string name = item.path().filename().string();
    if (!name.empty() && name[0] == '.') continue;  // our own temporary files, editor droppings
    // Lexically: a symbolic link keeps its own name and place (fs::relative would resolve it to where it
    // points, which can lie outside the folder and make an id like "../store/scan").
    relative.push_back(item.path().lexically_relative(folder).generic_string());
  }
  std::sort(relative.begin(), relative.end());
  if (relative.empty())
    throw InputError(folder.string() + ": data folder contains no mesh files (.ply, .obj, .vtk, .vtp)");
  for (const auto& r : relative) {
    DatasetEntry e;
    e.relative = r;
    e.file = folder / r;
    e.subject = fs::path(r).replace_extension().generic_string();
    d.entries.push_back(e);
  }
  return d;
}

Dataset read_subjects_csv(const fs::path& csv) {
  const CsvTable table = read_csv(csv);
  const int subject = table.column("subject");
  const int file = table.column("file");
  Dataset d;
  d.source = csv;
  std::set<std::string> seen;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const std::string where = csv.string() + ": line " + std::to_string(table.line_numbers[r]);
    DatasetEntry e;
    e.subject = table.rows[r][subject];
    e.relative = table.rows[r][file];
    if (e.subject.empty()) throw InputError(where + ": empty subject id");
    // Ids name the files the commands write (register's <subject>.ply): none may lead out of a folder.
    const fs::path id(e.subject);
    if (id.is_absolute() || std::any_of(id.begin(), id.end(), [](const fs::path& part) { return part == ".."; }))
      throw InputError(where + ": subject id '" + e.subject + "' is a path out of the folder (an absolute path or '..'); ids name output files");
    if (e.relative.empty()) throw InputError(where + ": empty file for subject '" + e.subject + "'");
    if (!seen.insert(e.subject).second) throw InputError(where + ": subject '" + e.subject + "' appears twice");
    e.file = fs::path(e.relative).is_absolute() ? fs::path(e.relative) : csv.parent_path() / e.relative;
    std::error_code unreadable;  // a name too long for the file system, say: bad input, not an internal error
    if (!fs::is_regular_file(e.file, unreadable))
      throw InputError(where + ": file '" + e.file.string() + "' of subject '" + e.subject + "' does not exist" +
                       (unreadable ? " (" + unreadable.message() + ")" : std::string()));
    d.entries.push_back(e);
  }
  if (d.entries.empty()) throw InputError(csv.string() + ": subjects file lists no subjects");
  return d;
}

const char* split_name(SplitPart part) {
  static constexpr EnumName<SplitPart> names[] = {{SplitPart::Train, "train"}, {SplitPart::Val, "val"}, {SplitPart::Test, "test"}};
  return enum_name(names, part);
}

std::string SplitPercentages::text() const {
  return std::to_string(train) + "/" + std::to_string(val) + "/" + std::to_string(test);
}

SplitPercentages parse_split(const std::string& text) {
  SplitPercentages s;
  char a = 0, b = 0;
  std::istringstream in(text);
  if (!(in >> s.train >> a >> s.val >> b >> s.test) || a != '/' || b != '/' || !in.eof() || s.train < 0 ||
      s.val < 0 || s.test < 0 || s.train + s.val + s.test != 100 || s.train == 0)
    throw UsageError("--split '" + text + "': expected train/val/test percentages summing to 100, e.g. 89/5/6");
  return s;
}

std::vector<SplitPart> assign_split(std::size_t count, const SplitPercentages& split) {
  std::vector<SplitPart> parts(count);
  for (std::size_t i = 0; i < count; ++i) {
    const int m = static_cast<int>(i % 100);
    parts[i] = m < split.test ? SplitPart::Test : (m < split.test + split.val ? SplitPart::Val : SplitPart::Train);
  }
  return parts;
}

}  // namespace ledvae
