// `study profile`: one subject's normative profile. The scan is encoded through the trained model
// (optionally Procrustes-aligned to the model's mean shape first); per region its code is compared
// with a reference cohort's codes (Mahalanobis distance, chi^2 and exact F percentiles, per-latent z),
// and the scan's per-vertex displacement from the decoded reference-mean code is written for maps
// (in mm when the model knows its unit).
// Results folder: results.csv (per region), latents.csv (per latent), displacement.ply/.csv,
// percentile.png and displacement.png (with a display), summary.json (ProfileSummary).
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis/core/progress.h"
#include "analysis/geometry/alignment.h"
#include "studies/study_output.h"
#include "studies/study_scan.h"
#include "encoder/runtime.h"

#include "workflows/register.h"

namespace ledvae {

// Restricts the reference to subjects whose `column` (of the reference subjects CSV) equals `value`;
// an empty value takes the profiled subject's own value from that table.
struct MatchRule {
  std::string column, value;
};

struct ProfileOptions {
  std::filesystem::path model_dir;
  std::filesystem::path reference;           // codes CSV of the reference cohort (ledvae encode); or, instead:
  // a normative model (`study normative`'s normative.json): each region against its norm at the subject's
  // age and covariates (its name -> value), no reference codes needed
  std::filesystem::path normative;
  std::optional<double> age;
  std::map<std::string, std::string> covariates;
  std::filesystem::path reference_subjects;  // subjects CSV of the reference cohort; needed by `match`
  std::vector<MatchRule> match;              // all must hold
  std::filesystem::path scan;                // the subject's mesh, in the model's template correspondence
  // The subject's id; empty: the scan's file stem. Only an explicit id leaves the reference (and gives
  // bare match values from its own row).
  std::string subject;
  std::optional<AlignMode> align;            // none: what the model was prepared with (--align model); with registration: none
  std::optional<double> mm_per_unit;         // of the displacement and RMS; default: the model's (model units when unknown)
  // A raw scan (any topology, holes, any pose): registered into the template's correspondence first
  // (workflows/register.h; model_dir, threads and device are taken from here). The output then also has
  // registered.ply, fit.ply (fit_distance, supported) and the figures scan.png and fit_distance.png.
  std::optional<RegisterOptions> registration;
  // register's regions.csv for a scan registered earlier (its rows for the subject): a region whose
  // registration is unreliable is marked so and never called deviating. With `registration` the study
  // measures the registration's reliability itself.
  std::filesystem::path registration_regions;
  bool allow_outliers = false;               // profile a scan the screening calls an outlier (workflows/scan_screening.h)
  std::filesystem::path out = "results/profile";
  bool force = false;                        // replace `out` if it exists
  int threads = 0;                           // LibTorch threads (0: all cores)
  Device device = Device::Cpu;
  std::string command_line;                  // for provenance
};

// One entry of summary.json's "regions". The percentile and p are exact for a new draw from the
// reference (F distribution); holm_p adjusts p across the regions, and `deviates` is holm_p < 0.05, so
// that a subject from the reference distribution has at most a 5 % chance of any region deviating.
struct ProfileRegion {
  std::string region;
  double mahalanobis = 0, percentile = 0, p = 1, holm_p = 1, chi2_percentile = 0;
  std::string flag;  // by the exact percentile, per region: "", "above_95th" or "above_99th"
  bool deviates = false;
  // "reliable" or "unreliable" when the scan's registration was measured (register's regions.csv
  // reliable column); "" when not known. An unreliable region never deviates: its code may be the
  // registration's error, not the anatomy.
  std::string registration;
};

// All latents at once against the reference (needs more reference subjects than latents).
struct ProfileOmnibus {
  int latents = 0;
  bool computed = false;  // false: too few reference subjects (note says so); JSON values null
  double mahalanobis = 0, percentile = 0, p = 1, chi2_percentile = 0;
  std::string note;
};

// summary.json's "alignment": the Procrustes mode and the RMS vertex distance to the mean shape.
struct ProfileAlignment {
  std::string mode = "none";
  double rms_before = 0, rms_after = 0;
};

struct ProfileSummary {
  StudyHeader header;
  std::string model;      // absolute, normalised
  std::string subject, scan, reference;
  std::size_t reference_n = 0;
  std::string match;      // the applied rules, "column=value,..."; empty without rules
  std::string normative;  // the normative model file when the profile used one (reference is then its cohort's codes file)
  std::optional<double> age;  // the subject's age, with a normative model
  std::string unit = "units";  // of the displacement files, the figure and the alignment RMS: "mm" when known
  double mm_per_unit = 1;
  double max_abs_displacement = 0;  // of the scan from the decoded reference mean, along the normals
  ProfileAlignment alignment;
  std::vector<ProfileRegion> regions;
  std::vector<std::string> above_95th, above_99th;  // region names, by the exact percentile
  std::vector<std::string> deviating;               // region names, Holm across regions at 5 %, reliable registration
  std::vector<std::string> unreliable_registration; // region names whose registration cannot be vouched for
  ProfileOmnibus omnibus;
  std::string screening;  // "ok", or the verdict and what was measured
  std::optional<RegistrationFit> registration_fit;  // when the profile registered a raw scan itself
};
void to_json(nlohmann::json& j, const ProfileRegion& r); void from_json(const nlohmann::json& j, ProfileRegion& r);
void to_json(nlohmann::json& j, const ProfileOmnibus& o); void from_json(const nlohmann::json& j, ProfileOmnibus& o);
void to_json(nlohmann::json& j, const ProfileAlignment& a); void from_json(const nlohmann::json& j, ProfileAlignment& a);
void to_json(nlohmann::json& j, const ProfileSummary& s); void from_json(const nlohmann::json& j, ProfileSummary& s);

// One region's row of results.csv and its latents' rows of latents.csv.
// A region's summary entry with what the tables and figures need besides.
struct ProfileRegionResult : ProfileRegion {
  double d2 = 0;
  Eigen::VectorXd code, reference_mean, reference_sd, z;  // kappa each
};

struct ProfileResult {
  ProfileSummary summary;
  std::vector<ProfileRegionResult> regions;  // model region order
  std::filesystem::path folder;              // the committed results folder
};

// UsageError for a bad option value (align, match without reference_subjects); InputError for bad data
// (an existing out without force, files, too few reference subjects, a singular reference covariance).
ProfileResult run_profile(const ProfileOptions& options);

}  // namespace ledvae
