// `study normative`: a normative model of every region's codes, and of all latents together, over age
// and other covariates of a reference cohort (analysis/stats/normative_model.h: the mean a natural cubic
// spline in age with cross-validated degrees of freedom plus linear covariates, the spread changing with
// age). Results folder: normative.json (the model file, a few kilobytes, that `study profile --normative`
// loads), fit.csv (per block: the chosen degrees of freedom, the error df, how the spread changes over the
// ages), bands.csv (the growth chart: per block, latent and age on a grid, the normative mean and its
// central 95 % predictive band at the covariates' baseline), growth_charts.png (with a display), summary.json.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "analysis/io/codes.h"
#include "analysis/stats/normative_model.h"
#include "studies/study_output.h"

namespace ledvae {

struct NormativeOptions {
  std::filesystem::path reference;           // codes CSV of the reference cohort (ledvae encode)
  std::filesystem::path reference_subjects;  // subjects CSV: subject, the age column, the covariates
  std::string age = "age";                   // its column of ages (any unit; the model file records the name)
  std::vector<std::string> covariates;       // further columns: numeric ones linear, others as levels (the first sorted level the baseline)
  NormativeFitOptions fit;
  std::filesystem::path out = "results/normative";
  bool force = false;
  std::string command_line;
};

// One block's model: a region's latents, or "all" of them.
struct NormativeBlock {
  std::string name;
  std::vector<std::string> latents;  // the codes CSV's column names
  NormativeModel model;
};

// What normative.json holds.
struct NormativeFile {
  std::string age;                          // the age column's name
  double age_min = 0, age_max = 0;
  std::vector<std::string> covariates;      // the columns asked for
  std::vector<std::string> design;          // their design columns: "bmi", or "sex=M" (1 for that level, 0 otherwise)
  std::map<std::string, std::vector<std::string>> levels;  // of each categorical covariate, sorted (the first the baseline)
  std::optional<CodeKind> code_kind;
  std::size_t reference_n = 0;
  std::string reference;
  std::vector<NormativeBlock> regions;
  std::optional<NormativeBlock> all;        // absent when the reference cannot carry every latent at once
};
void write_normative_file(const std::filesystem::path& file, const NormativeFile& model);
NormativeFile read_normative_file(const std::filesystem::path& file);  // InputError naming the file and what is wrong
// A new subject's design row from its covariate values by column name ("sex" -> "M"); InputError for a
// missing one, a level the reference did not have, or a non-number for a numeric covariate.
Eigen::RowVectorXd normative_design_row(const NormativeFile& model, const std::map<std::string, std::string>& values);

// Growth charts, one panel per region: the normative mean of one latent over the reference's ages at
// the given covariates, its central 95 % predictive band (dashed), and a subject's point when given. The
// latent shown is the subject's most deviating one (largest |t|), else the region's first.
struct GrowthChartSubject {
  double age = 0;
  std::vector<Eigen::VectorXd> codes;  // per region, its latents
};
struct GrowthChartPanel {
  std::string region, latent;
  std::vector<double> age, mean, lower, upper;
  std::optional<std::pair<double, double>> subject;  // (age, value)
};
std::vector<GrowthChartPanel> growth_chart_panels(const NormativeFile& model, const Eigen::RowVectorXd& covariates,
                                                  const std::optional<GrowthChartSubject>& subject = std::nullopt);
// growth_charts.png of the panels (needs a display: the caller checks StudyOutput::figures_possible).
void render_growth_charts(const std::vector<GrowthChartPanel>& panels, const std::string& age_name, const std::filesystem::path& png);

struct NormativeSummary {
  StudyHeader header;
  std::string reference, reference_subjects, age;
  std::size_t reference_n = 0;
  double age_min = 0, age_max = 0;
  std::vector<std::string> covariates;
  struct Block {
    std::string name;
    int latents = 0, age_df = 0, spread_df = 0;
    double error_df = 0, spread_ratio = 1;  // the largest over the smallest predictive spread across the ages
  };
  std::vector<Block> blocks;
  std::string all_note;  // why there is no model of all latents at once, when there is none
};
void to_json(nlohmann::json& j, const NormativeSummary& s);

// UsageError for bad options; InputError for bad data (files, missing ages or covariates, too few subjects).
StudyResult<NormativeSummary> run_normative(const NormativeOptions& options);

}  // namespace ledvae
