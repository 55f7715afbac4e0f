#include "studies/study_output.h"

#include <cstdio>

#include "analysis/core/enum_names.h"
#include "analysis/core/errors.h"
#include "analysis/core/version.h"
#include "analysis/shape/model_directory.h"
#include "studies/study_data.h"
#include "viz/display.h"

namespace ledvae {

namespace fs = std::filesystem;

void to_json(nlohmann::json& j, const Figures& f) {
  if (!f.skipped.empty()) j = "skipped: " + f.skipped;
  else j = f.files;
}

void from_json(const nlohmann::json& j, Figures& f) {
  f = Figures();
  if (j.is_string()) {
    const std::string text = j.get<std::string>();
    f.skipped = text.rfind("skipped: ", 0) == 0 ? text.substr(9) : text;
  } else if (j.is_array()) {
    f.files = j.get<std::vector<std::string>>();
  }
}

constexpr EnumName<StudyKind> kStudyNames[] = {
    {StudyKind::Eigenprojections, "eigenprojections"}, {StudyKind::Normality, "normality"}, {StudyKind::Locality, "locality"},
    {StudyKind::SignedDistance, "signed-distance"},    {StudyKind::Compare, "compare"},     {StudyKind::Associate, "associate"},
    {StudyKind::Profile, "profile"},                   {StudyKind::Traversals, "traversals"}, {StudyKind::Interpolate, "interpolate"},
    {StudyKind::Swap, "swap"},                         {StudyKind::Manipulate, "manipulate"}, {StudyKind::Normative, "normative"},
    {StudyKind::Change, "change"}};

const char* study_kind_name(StudyKind kind) { return enum_name(kStudyNames, kind); }

StudyKind parse_study_kind(const std::string& name) {
  if (const std::optional<StudyKind> kind = find_enum(kStudyNames, name)) return *kind;
  throw InputError("study '" + name + "' is not one this program writes");
}

void to_json(nlohmann::json& j, const StudyHeader& h) {
  j = {{"study", study_kind_name(h.study)}, {"program", h.program}, {"command_line", h.command_line}, {"figures", h.figures}};
  if (h.codes) j["code_kind"] = code_kind_name(*h.codes);
}

void from_json(const nlohmann::json& j, StudyHeader& h) {
  h.study = parse_study_kind(j.at("study").get<std::string>());
  h.program = j.value("program", "");
  h.command_line = j.value("command_line", "");
  h.figures = j.contains("figures") ? j["figures"].get<Figures>() : Figures();
  h.codes.reset();
  if (j.contains("code_kind")) {
    try {
      h.codes = parse_code_kind(j["code_kind"].get<std::string>());
    } catch (const UsageError&) {
      throw InputError("code_kind '" + j["code_kind"].get<std::string>() + "' is neither eigenprojection nor mu");
    }
  }
}

StudyOutput::StudyOutput(const fs::path& destination, bool replace_existing, StudyKind study, const std::string& command_line)
    : staged_(destination, replace_existing), study_(study), command_line_(command_line) {}

StudyHeader StudyOutput::header() const {
  return {study_, "ledvae " + std::string(kLedvaeVersion), command_line_, figures_, codes_};
}

bool StudyOutput::figures_possible() {
  if (display_available()) return true;
  if (figures_.skipped.empty()) {
    figures_.skipped = "no X display";
    std::fprintf(stderr, "figures skipped: no X display (run under xvfb-run -a to get them)\n");
  }
  return false;
}

void StudyOutput::write_csv(const std::string& file_name, const std::vector<std::string>& header,
                            const std::vector<std::vector<std::string>>& rows) const {
  write_csv_table(folder() / file_name, header, rows);
}

void StudyOutput::commit_json(const nlohmann::json& summary) {
  write_file_atomically(folder() / "summary.json", [&](std::ostream& f) { f << write_json_text(summary); });
  staged_.commit();
}

nlohmann::json read_study_summary(const fs::path& folder) {
  const fs::path file = folder / "summary.json";
  if (!fs::exists(file)) throw InputError(folder.string() + ": no summary.json (not a study results folder)");
  try {
    return nlohmann::json::parse(read_file_bytes(file));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file.string() + ": not valid JSON (" + e.what() + ")");
  }
}

}  // namespace ledvae
