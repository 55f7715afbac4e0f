// Locality on the released FLAME-topology template: a population whose regions are correlated (as in
// real faces: r = 0.6 between same-index factors of any two regions, tangential motion 1.9 times the
// normal), prepared with the default field (no training: encode's default codes are the exact local
// eigenprojections). Needs ../shared.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "analysis/core/files.h"
#include "analysis/core/parallel.h"
#include "analysis/io/csv.h"
#include "analysis/synthetic/synthetic_population.h"
#include "studies/compare_study.h"
#include "studies/locality_study.h"
#include "test_support.h"
#include "workflows/encode.h"
#include "workflows/populations.h"
#include "workflows/prepare.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;

struct FlameSetup {
  fs::path template_file;
  TemplateOptions options;
  SynthOptions population(int subjects, std::uint64_t seed) const {
    SynthOptions s;
    s.subjects = subjects;
    s.seed = seed;
    s.region_correlation = 0.6;
    s.tangential = 1.9;
    return s;
  }
};

fs::path prepare_flame(const FlameSetup& f, const fs::path& dir) {
  const Template t = load_template(f.template_file, f.options);
  write_synthetic_population(t, f.population(300, 21), dir / "train", false, hardware_threads());
  PrepareOptions p;
  p.template_file = f.template_file;
  p.template_options = f.options;
  p.subjects_csv = dir / "train" / "subjects.csv";
  p.mm_per_unit = 1000;
  p.out = dir / "model";
  prepare_model(p);
  return p.out;
}

// Ten cohorts, one per region: the cases' factor 1 of that region is +1 sd, so no vertex outside the
// region differs between the groups (the global size factor is left out: it is not regional). With
// encode's default codes, compare finds the changed region every time, and the locality study of the
// same model finds the codes exactly local. Other regions flagged are then chance alone: with one strong
// true region among twelve, Benjamini-Hochberg admits a null region at p < 2 * 0.05 / 12, so ten cohorts
// expect 10 * 11 * 0.0083 = 0.9 of them (Poisson: P(more than 3) = 1.3 %); codes that borrow from
// their neighbours flag several per cohort (the LED-VAE's mu: 7 over 12 cohorts, scripts/locality_benchmark.sh).
TEST(Locality, CorrelatedFlameCohortsFlagTheChangedRegionAndTheCodesAreExactlyLocal) {
  LEDVAE_REQUIRE_SHARED_TEMPLATE(flame, "head_flame5023.ply");
  testing::ScratchDir dir;
  FlameSetup f{flame, {}};
  f.options.palette = flame.parent_path() / "head_flame5023.regions.csv";
  f.options.include_contours = true;
  const fs::path model = prepare_flame(f, dir.path());
  const Template t = load_template(f.template_file, f.options);
  int false_regions = 0;
  std::vector<std::string> found;
  for (int region = 0; region < 10; ++region) {
    const std::string name = t.regions()[static_cast<size_t>(region)].name, cohort = "cohort_" + name;
    SynthOptions s = f.population(200, 500 + static_cast<std::uint64_t>(region));
    s.size_std = 0;
    s.shifts = {parse_factor_shift(name + ":1:1", t, s.factors_per_region)};
    write_synthetic_population(t, s, dir.path() / cohort, false, hardware_threads());
    EncodeOptions e;
    e.model_dir = model;
    e.scans = read_subjects_csv(dir.path() / cohort / "subjects.csv");
    e.out = dir.path() / (cohort + ".csv");
    encode_scans(e);
    CompareOptions c;
    c.codes = e.out;
    c.subjects = dir.path() / cohort / "subjects.csv";
    c.group = "group";
    c.reference = "control";
    c.permutations = 0;
    c.out = dir.path() / ("compare_" + name);
    const CompareResult r = run_compare(c);
    EXPECT_EQ(r.summary.header.codes, CodeKind::Eigenprojection);
    bool changed_found = false;
    for (const CompareRegion& x : r.regions)
      if (x.region == name) changed_found = x.q < 0.05;
    EXPECT_TRUE(changed_found) << name;
    for (const std::string& flagged : r.summary.significant_at_q_0_05)
      if (flagged != name) {
        ++false_regions;
        found.push_back(name + " -> " + flagged);
      }
  }
  EXPECT_LE(false_regions, 3) << ::testing::PrintToString(found);

  LocalityOptions o;
  o.model_dir = model;
  o.meshes = 8;
  o.out = dir.path() / "locality";
  const LocalityResult l = run_locality_study(o);
  ASSERT_EQ(l.summary.codes.size(), 1u);  // prepared only: the eigenprojections
  EXPECT_LE(l.summary.codes[0].off_diagonal_share, 0.05);
  for (Eigen::Index p = 0; p < l.change[0].rows(); ++p) EXPECT_GT(l.change[0](p, p), 0.02) << l.regions[static_cast<size_t>(p)];
  const nlohmann::json summary = nlohmann::json::parse(read_file_bytes(l.folder / "summary.json"));
  EXPECT_EQ(summary.get<LocalitySummary>().codes[0].codes, "eigenprojection");
}

}  // namespace
}  // namespace ledvae
