// The results folder of a study: staged beside its destination (it appears only when complete),
// the figures it wrote or why it wrote none, and summary.json — the study's typed summary, whose
// head (study, program, command line, figures) is the same for every study.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "analysis/core/files.h"
#include "analysis/io/codes.h"

namespace ledvae {

// The figures of a study (PNG names inside its folder), or why there are none. In JSON a list of
// names, or the string "skipped: <reason>".
struct Figures {
  std::vector<std::string> files;
  std::string skipped;  // non-empty: no figures, for this reason
};
void to_json(nlohmann::json& j, const Figures& f); void from_json(const nlohmann::json& j, Figures& f);

// The studies, by the name their summary.json's "study" and the `study` command use.
enum class StudyKind {
  Eigenprojections, Normality, Locality, SignedDistance, Compare, Associate, Profile, Traversals, Interpolate, Swap, Manipulate, Normative, Change
};
const char* study_kind_name(StudyKind kind);
// InputError naming the study for a name no study of this program writes.
StudyKind parse_study_kind(const std::string& name);

// The head of every summary.json.
struct StudyHeader {
  StudyKind study = StudyKind::Normality;
  std::string program;       // "ledvae <version>"
  std::string command_line;
  Figures figures;
  std::optional<CodeKind> codes;  // "code_kind": the codes studied when the input says; else not written
};
// What a study returns when its summary says everything: the summary and the committed folder.
template <class Summary>
struct StudyResult {
  Summary summary;
  std::filesystem::path folder;
};

void to_json(nlohmann::json& j, const StudyHeader& h); void from_json(const nlohmann::json& j, StudyHeader& h);

class StudyOutput {
 public:
  // Refuses (InputError) an existing non-empty destination unless replace_existing.
  StudyOutput(const std::filesystem::path& destination, bool replace_existing, StudyKind study, const std::string& command_line);

  const std::filesystem::path& folder() const { return staged_.path(); }  // write here
  const std::filesystem::path& destination() const { return staged_.destination(); }
  // The header for the summary: study, program, command line, the figures added so far (or skipped).
  StudyHeader header() const;

  // True when figures can be rendered (an X display); otherwise records the reason once and says on
  // stderr how to get them.
  bool figures_possible();
  void add_figure(const std::string& file_name) { figures_.files.push_back(file_name); }
  // The kind of codes the study read (a codes CSV's code_kind), recorded in the header.
  void set_code_kind(std::optional<CodeKind> kind) { codes_ = kind; }

  void write_csv(const std::string& file_name, const std::vector<std::string>& header,
                 const std::vector<std::vector<std::string>>& rows) const;
  // Writes summary.json (the summary's to_json) and moves the folder into place.
  template <class Summary>
  void commit(const Summary& summary) {
    commit_json(nlohmann::json(summary));
  }

 private:
  void commit_json(const nlohmann::json& summary);
  StagedDirectory staged_;
  StudyKind study_;
  std::string command_line_;
  std::optional<CodeKind> codes_;
  Figures figures_;
};

// A results folder's summary.json: InputError naming the folder when there is none or it is not JSON.
nlohmann::json read_study_summary(const std::filesystem::path& folder);

}  // namespace ledvae
