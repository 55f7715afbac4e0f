// `study eigenprojections` and `study normality`: the normality tables of studies/normality_report.h
// on the local eigenprojections of a model's meshes (standardised per component, as the local
// eigenprojection loss of Foti et al., CGF 2023 uses them), or on any numeric columns of a CSV.
// Both write results.csv, blocks.csv and summary.json into the results folder; eigenprojections also
// writes values.csv (the standardised projections, one row per mesh) and, with a display, the
// distribution grid and QQ plots of the most non-normal components.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis/core/progress.h"
#include "analysis/stats/multiplicity.h"
#include "studies/normality_report.h"
#include "studies/study_output.h"

namespace ledvae {

// What both studies share.
struct NormalityTestOptions {
  std::filesystem::path out;  // results folder
  bool force = false;         // replace `out` if it exists
  Adjustment adjustment = Adjustment::BenjaminiHochberg;  // of the q-values
  double q = 0.05;            // threshold of the summary counts
  int threads = 0;            // 0: all cores; negative is a UsageError
  std::string command_line;   // for provenance
};

struct EigenprojectionOptions : NormalityTestOptions {
  EigenprojectionOptions() { out = "results/eigenprojections"; }
  std::filesystem::path model_dir;  // prepared model directory (training not needed)
  // At most one of these: a folder of meshes or a subjects CSV (subject,file) to study instead of the
  // model's own dataset; empty: the model's own.
  std::filesystem::path data, subjects;
  std::string split = "train";  // train, val, test or all (the model's own dataset only)
};

struct NormalityOptions : NormalityTestOptions {
  NormalityOptions() { out = "results/normality"; }
  std::filesystem::path table;       // CSV; a `subject` column, if present, names the rows
  std::vector<std::string> columns;  // empty: every numeric column
};

// summary.json of either study. The study is header.study: "eigenprojections" writes model, source
// and split (and figures); "normality" writes table (and no figures).
struct NormalitySummary {
  StudyHeader header;
  std::string model;   // absolute, normalised model directory
  std::string source;  // the mesh folder, subjects CSV or the model's coordinates file
  std::string split;   // "all" for a mesh folder or subjects CSV
  std::string table;   // the CSV as given
  NormalityCounts normality;
};
void to_json(nlohmann::json& j, const NormalitySummary& s); void from_json(const nlohmann::json& j, NormalitySummary& s);

struct NormalityStudyResult {
  std::filesystem::path folder;  // the committed results folder
  NormalitySummary summary;
  NormalityReport report;
};

// UsageError for a bad option value, InputError for bad data (naming the file, column or block).
NormalityStudyResult run_eigenprojection_study(const EigenprojectionOptions& options, const Progress& progress);
NormalityStudyResult run_normality_study(const NormalityOptions& options);

}  // namespace ledvae
