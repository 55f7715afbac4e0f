// `study change`: how one subject's shape changed between two scans, against the noise of scanning and
// registering the same face twice, measured on a test-retest cohort (codes of subjects scanned twice
// with no real change; analysis/stats/retest_noise.h). Per region the code change, its p-value for "no
// change beyond the noise" (the larger of Hotelling's T^2 against the test-retest covariance, exact for
// normal noise, and a bootstrap-calibrated multivariate t test for the heavy tail of registration
// noise), Holm across regions; per latent the change with its no-change 95 % interval; the displacement in mm between the
// two registered meshes (the later rigidly fitted onto the earlier over the regions both registrations
// vouch for). A region whose registration is unreliable in either scan is marked so and never called changed.
// Results folder: results.csv (per region), latents.csv (per latent), displacement.ply/.csv (on the
// earlier mesh: the change along its normals and its length), change.png (with a display), before_/after_
// registered.ply and fit.ply (with --register), summary.json (ChangeSummary).
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "analysis/geometry/alignment.h"
#include "analysis/stats/retest_noise.h"
#include "encoder/runtime.h"
#include "studies/study_output.h"
#include "workflows/register.h"

namespace ledvae {

struct ChangeOptions {
  std::filesystem::path model_dir;
  std::filesystem::path before, after;  // the two scans: meshes in the model's correspondence, or raw scans with `registration`
  std::string subject;                  // the subject's id in before_regions and after_regions; empty: each scan's file stem
  // The test-retest cohort: codes CSVs (ledvae encode, same model and code kind) of the first and the
  // second scan of subjects whose shape did not change between them, matched by subject id.
  std::filesystem::path retest_first, retest_second;
  // register's regions.csv of the test-retest registrations (first and second scans): per region, only the
  // subjects whose two registrations are both reliable there measure the noise, as only such a region of
  // the patient is ever called changed. Without them every subject counts in every region.
  std::filesystem::path retest_first_regions, retest_second_regions;
  std::optional<AlignMode> align;       // none: what the model was prepared with; with registration: none
  std::optional<double> mm_per_unit;    // of the displacement; default the model's (model units when unknown)
  std::optional<RegisterOptions> registration;  // raw scans, registered first (workflows/register.h)
  // register's regions.csv of each scan when they were registered earlier (rows of `subject`, else of the scan's file stem).
  std::filesystem::path before_regions, after_regions;
  std::filesystem::path out = "results/change";
  bool force = false;
  int bootstrap = RetestNoiseOptions{}.bootstrap;  // draws calibrating the heavy-tailed test; 0: the normal test alone
  std::uint64_t seed = RetestNoiseOptions{}.seed;
  int threads = 0;
  Device device = Device::Cpu;
  std::string command_line;
};

struct ChangeRegion {
  std::string region;
  std::size_t retest_n = 0;       // the test-retest subjects measuring this region's noise
  double t2 = 0, percentile = 0, p = 1, holm_p = 1;
  double p_normal = 1, p_heavy_tailed = 1;  // the two tests p is the larger of (analysis/stats/retest_noise.h)
  std::string noise_tail;         // the t fitted to the noise: "t, 3 df"; "normal" when the normal fits best
  bool changed = false;           // holm_p < 0.05 and the registration reliable in both scans
  std::string note;               // why the region was not tested (too few reliable test-retest pairs); p is then 1
  std::string registration;       // "reliable", "unreliable" (in either scan) or "" (not known)
  double displacement_median = 0, displacement_max = 0;  // of the change's length over its vertices (unit of the summary)
};

struct ChangeSummary {
  StudyHeader header;
  std::string model, before, after, retest_first, retest_second;
  std::size_t retest_n = 0;
  std::string unit = "units";
  double mm_per_unit = 1;
  double max_displacement = 0;  // the longest vertex change
  double rigid_rms = 0;         // RMS vertex distance after the rigid fit of the later mesh onto the earlier
  std::vector<ChangeRegion> regions;
  std::vector<std::string> changed, unreliable_registration;
};
void to_json(nlohmann::json& j, const ChangeRegion& r); void from_json(const nlohmann::json& j, ChangeRegion& r);
void to_json(nlohmann::json& j, const ChangeSummary& s); void from_json(const nlohmann::json& j, ChangeSummary& s);

struct ChangeLatent {
  std::string region, latent;
  double before = 0, after = 0, change = 0, noise_sd = 0, z = 0, half_width_95 = 0;
};

struct ChangeResult {
  ChangeSummary summary;
  std::vector<ChangeLatent> latents;
  std::filesystem::path folder;
};

// UsageError for contradictory options; InputError for bad data (scans, codes files of another model or
// kind, subjects in one retest file and not the other, too few of them, an existing out without force).
ChangeResult run_change(const ChangeOptions& options);

}  // namespace ledvae
