// `study change` and the patient report end to end on the phantom: raw scans made from meshes in
// correspondence (re-meshed, noise along the normals, holes, another pose), registered into a PCA model's
// correspondence. The test-retest cohort is 20 subjects scanned twice; three other subjects scanned twice
// must show no change, and one whose forehead grew between its scans must show a change there and
// nowhere else. The fixture is built once per process (the suite is one ctest entry, tests/CMakeLists.txt).
#include "studies/change_study.h"
#include "studies/normative_study.h"
#include "studies/patient_report.h"
#include "studies/profile_study.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <cstring>
#include <regex>

#include <nlohmann/json.hpp>
#include <unistd.h>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/geometry/normals.h"
#include "analysis/io/csv.h"
#include "analysis/io/mesh_io.h"
#include "analysis/synthetic/raw_scan.h"
#include "encoder/trained_model.h"
#include "encoder/trainer.h"
#include "phantom_model.h"
#include "test_support.h"
#include "workflows/encode.h"
#include "workflows/loaded_model.h"

namespace ledvae {
namespace {

namespace fs = std::filesystem;

Mesh subject_mesh(const fs::path& dir, int subject) {
  char name[32];
  std::snprintf(name, sizeof name, "subject_%05d.ply", subject);
  return read_mesh(dir / "pop" / "meshes" / name);
}

// What a camera gives of `truth`: its own topology, 0.2 mm noise, two holes, a pose of its own.
void write_raw_scan(const Mesh& truth, std::uint64_t seed, const fs::path& file) {
  ScanSimulation s;
  s.vertices = 1500;
  s.noise = 0.002;  // the phantom's unit is 100 mm
  s.holes = 2;
  s.hole_radius = 0.05;
  s.rotation_degrees = {static_cast<double>(seed % 7), static_cast<double>(seed % 11) - 5, 0};
  s.seed = seed;
  write_ply(file, simulate_scan(truth, s).scan);
}

// The region's vertices pushed out along the normals by `amount` at its vertex nearest its centroid,
// falling smoothly to zero at its farthest vertex (nothing outside it moves).
Mesh grown(const Mesh& truth, const std::vector<int>& region, double amount) {
  Eigen::RowVector3d centroid = Eigen::RowVector3d::Zero();
  for (int v : region) centroid += truth.V.row(v);
  centroid /= static_cast<double>(region.size());
  int centre = region.front();
  for (int v : region)
    if ((truth.V.row(v) - centroid).norm() < (truth.V.row(centre) - centroid).norm()) centre = v;
  double radius = 0;
  for (int v : region) radius = std::max(radius, (truth.V.row(v) - truth.V.row(centre)).norm());
  const Vertices normals = vertex_normals(truth.V, truth.F);
  Mesh out = truth;
  for (int v : region) {
    const double r = (truth.V.row(v) - truth.V.row(centre)).norm() / radius, t = std::max(0.0, 1 - r * r);
    out.V.row(v) += amount * t * t * normals.row(v);
  }
  return out;
}

class ChangeStudy : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!root_) build();
    ASSERT_TRUE(ready_) << "the suite's model and scans could not be built (see the first failure)";
  }
  static void TearDownTestSuite() {
    delete root_;
    root_ = nullptr;
  }
  static fs::path dir() { return root_->path(); }
  static RegisterOptions registration() {
    RegisterOptions r;
    r.mm_per_unit = 100;
    return r;
  }
  static ChangeOptions change(int patient) {
    ChangeOptions o;
    o.model_dir = model_;
    o.retest_first = dir() / "first.csv";
    o.retest_second = dir() / "second.csv";
    o.retest_first_regions = dir() / "registered_first" / "regions.csv";
    o.retest_second_regions = dir() / "registered_second" / "regions.csv";
    o.registration = registration();
    o.mm_per_unit = 100;
    o.threads = 2;
    o.before = dir() / "patients" / ("p" + std::to_string(patient) + "_before.ply");
    o.after = dir() / "patients" / ("p" + std::to_string(patient) + "_after.ply");
    o.out = dir() / ("change_" + std::to_string(patient));
    return o;
  }
  static void build() {
    root_ = new testing::ScratchDir();
    model_ = testing::prepare_phantom_model(dir(), testing::phantom_population(40, 9));
    TrainOptions pca;
    pca.arch = Arch::Pca;
    train_model(model_, pca);
    for (const char* folder : {"first", "second", "patients"}) fs::create_directories(dir() / folder);
    for (int i = 0; i < 20; ++i) {
      const Mesh truth = subject_mesh(dir(), i);
      write_raw_scan(truth, static_cast<std::uint64_t>(2 * i + 1), dir() / "first" / ("s" + std::to_string(i) + ".ply"));
      write_raw_scan(truth, static_cast<std::uint64_t>(2 * i + 2), dir() / "second" / ("s" + std::to_string(i) + ".ply"));
    }
    // Registered (regions.csv: where each registration can be vouched for), then encoded.
    for (const std::string folder : {"first", "second"}) {
      RegisterOptions r = registration();
      r.model_dir = model_;
      r.scans = list_mesh_folder(dir() / folder, true);
      r.out = dir() / ("registered_" + folder);
      r.threads = 2;
      register_scans(r);
      EncodeOptions e;
      e.model_dir = model_;
      e.scans = read_subjects_csv(r.out / "subjects.csv");
      e.out = dir() / (folder + ".csv");
      e.threads = 2;
      encode_scans(e);
    }
    const LoadedModel loaded(model_, Device::Cpu, 1);
    const TrainedModel& network = *loaded.network();
    regions_ = network.region_names();
    const auto grown_region = std::find(regions_.begin(), regions_.end(), kGrownRegion);
    ASSERT_NE(grown_region, regions_.end());
    const std::vector<int>& grown_vertices = network.region_vertices()[static_cast<size_t>(grown_region - regions_.begin())];
    for (int p = 30; p < 34; ++p) {
      const Mesh truth = subject_mesh(dir(), p);
      const ChangeOptions o = change(p);
      write_raw_scan(truth, static_cast<std::uint64_t>(100 + p), o.before);
      write_raw_scan(p == kGrown ? grown(truth, grown_vertices, 0.04) : truth, static_cast<std::uint64_t>(200 + p), o.after);  // 4 mm
      changes_.push_back(run_change(o));
    }
    ready_ = true;
  }
  static constexpr int kGrown = 33;
  static inline const std::string kGrownRegion = "forehead";
  static inline testing::ScratchDir* root_ = nullptr;
  static inline bool ready_ = false;
  static inline fs::path model_;
  static inline std::vector<std::string> regions_;
  static inline std::vector<ChangeResult> changes_;  // patients 30 to 33
};

TEST_F(ChangeStudy, RegistrationNoiseIsNoChangeAndAGrownForeheadIsFoundThereAlone) {
  for (const ChangeResult& r : changes_) {
    const bool grows = r.folder.filename() == "change_" + std::to_string(kGrown);
    EXPECT_EQ(r.summary.retest_n, 20u);
    EXPECT_EQ(r.summary.unit, "mm");
    if (grows) {
      EXPECT_EQ(r.summary.changed, std::vector<std::string>{kGrownRegion});
      // The displacement map shows the growth where it is: the region's largest change near the 4 mm planted.
      for (const ChangeRegion& region : r.summary.regions) {
        if (region.region == kGrownRegion) {
          EXPECT_NEAR(region.displacement_max, 4.0, 1.5);
        }
      }
    } else {
      EXPECT_TRUE(r.summary.changed.empty()) << r.folder << ": " << r.summary.changed.front();
    }
    for (const ChangeRegion& region : r.summary.regions) {
      EXPECT_TRUE(region.registration == "reliable" || region.registration == "unreliable") << region.region;
      EXPECT_GE(region.holm_p, region.p);
      if (region.registration == "unreliable") {
        EXPECT_FALSE(region.changed);
      }
      if (region.note.empty()) {  // tested: p is the larger of the normal and the heavy-tailed test
        EXPECT_EQ(region.p, std::max(region.p_normal, region.p_heavy_tailed)) << region.region;
        EXPECT_FALSE(region.noise_tail.empty());
      }
    }
    EXPECT_TRUE(fs::exists(r.folder / "before_registered.ply"));
    EXPECT_TRUE(fs::exists(r.folder / "after_fit.ply"));
    EXPECT_EQ(read_csv(r.folder / "results.csv").rows.size(), regions_.size());
    EXPECT_EQ(read_csv(r.folder / "latents.csv").rows.size(), regions_.size() * 3);
    EXPECT_EQ(read_study_summary(r.folder).at("study"), "change");
  }
}

TEST_F(ChangeStudy, ARetestSubjectWithOneScanAndANoiselessCohortAreRefused) {
  {
    std::ofstream partial(dir() / "partial.csv");
    const CsvTable first = read_csv(dir() / "first.csv");
    std::string header;
    for (const std::string& c : first.header) header += (header.empty() ? "" : ",") + c;
    partial << header << "\n";
    for (size_t row = 0; row + 1 < first.rows.size(); ++row) {
      std::string line;
      for (const std::string& c : first.rows[row]) line += (line.empty() ? "" : ",") + c;
      partial << line << "\n";
    }
  }
  ChangeOptions o = change(30);
  o.retest_second = dir() / "partial.csv";
  o.registration.reset();
  o.before = dir() / "change_30" / "before_registered.ply";
  o.after = dir() / "change_30" / "after_registered.ply";
  o.out = dir() / "refused";
  const std::string missing = testing::input_error_of([&] { run_change(o); });
  EXPECT_NE(missing.find("partial.csv: no row for subject"), std::string::npos) << missing;
  EXPECT_NE(missing.find("needs both scans"), std::string::npos) << missing;
  EXPECT_FALSE(fs::exists(dir() / "refused"));
  o.retest_first = o.retest_second = dir() / "first.csv";
  const std::string singular = testing::input_error_of([&] { run_change(o); });
  EXPECT_NE(singular.find("singular"), std::string::npos) << singular;
  o.retest_second.clear();
  EXPECT_THROW(run_change(o), UsageError);
  // The registered meshes of an earlier run, with the reliability register wrote for them, give the same codes' change.
  o = change(kGrown);
  o.registration.reset();
  o.before = dir() / ("change_" + std::to_string(kGrown)) / "before_registered.ply";
  o.after = dir() / ("change_" + std::to_string(kGrown)) / "after_registered.ply";
  o.out = dir() / "change_registered_earlier";
  const ChangeResult again = run_change(o);
  EXPECT_EQ(again.summary.changed, std::vector<std::string>{kGrownRegion});
  for (const ChangeRegion& region : again.summary.regions) EXPECT_EQ(region.registration, "") << region.region;
}

// Chromium, headless, with no network (a fresh network namespace when this runs as root); returns its log.
std::string run_chromium(const std::string& arguments, const fs::path& log) {
  const bool isolated = geteuid() == 0 && std::system("unshare -n true 2>/dev/null") == 0;
  const std::string command = std::string(isolated ? "unshare -n " : "") +
                              "chromium --headless --no-sandbox --disable-dev-shm-usage --use-angle=swiftshader --enable-unsafe-swiftshader "
                              "--hide-scrollbars --virtual-time-budget=8000 " + arguments + " > " + log.string() + " 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0) << read_file_bytes(log);
  return read_file_bytes(log);
}

// Pixels of an area of the page that are not the white background: the drawn face, shaded and coloured.
long drawn_pixels(const testing::PngImage& image, int x0, int y0, int x1, int y1) {
  long n = 0;
  for (int y = y0; y < std::min(y1, image.height); ++y)
    for (int x = x0; x < std::min(x1, image.width); ++x) {
      const unsigned char* p = image.at(x, y);
      n += std::min({p[0], p[1], p[2]}) < 235;
    }
  return n;
}

TEST_F(ChangeStudy, ThePatientReportRendersOfflineItsViewTurnsAndItPrintsOnOneOrTwoPages) {
  // The grown patient's later scan profiled against a normative model of the test-retest cohort's first scans.
  {
    std::ofstream subjects(dir() / "first_subjects.csv");
    subjects << "subject,age,sex\n";
    for (int i = 0; i < 20; ++i) subjects << "s" << i << "," << 2 + 0.5 * i << "," << (i % 2 ? "F" : "M") << "\n";
  }
  NormativeOptions n;
  n.reference = dir() / "first.csv";
  n.reference_subjects = dir() / "first_subjects.csv";
  n.covariates = {"sex"};
  n.fit.max_age_df = 2;
  n.out = dir() / "normative";
  run_normative(n);
  ProfileOptions p;
  p.model_dir = model_;
  p.normative = dir() / "normative" / "normative.json";
  p.age = 6.5;
  p.covariates = {{"sex", "F"}};
  p.scan = dir() / "patients" / ("p" + std::to_string(kGrown) + "_after.ply");
  p.registration = registration();
  p.mm_per_unit = 100;
  p.allow_outliers = true;
  p.out = dir() / "profile";
  const ProfileResult profile = run_profile(p);
  ASSERT_TRUE(profile.summary.registration_fit.has_value());
  EXPECT_LT(profile.summary.registration_fit->distance_median, 1.0);  // mm
  EXPECT_EQ(profile.summary.registration_fit->unit, "mm");

  PatientReportOptions o;
  o.profile = profile.folder;
  o.change = dir() / ("change_" + std::to_string(kGrown));
  o.out = dir() / "patient.html";
  o.pdf = dir() / "patient.pdf";
  write_patient_report(o);
  const std::string html = read_file_bytes(o.out);
  // Self-contained: nothing is fetched (three.js is inlined), and the page reads without a table.
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_EQ(html.find("<link "), std::string::npos);
  EXPECT_EQ(html.find("<table"), std::string::npos);
  EXPECT_NE(html.find("THREE.OrbitControls"), std::string::npos);
  EXPECT_NE(html.find("Change since the earlier scan"), std::string::npos);
  EXPECT_NE(html.find(kGrownRegion + "</strong> changed"), std::string::npos);
  // A scan the screening calls an outlier (profiled with --allow-outliers) says so before the verdict.
  EXPECT_EQ(html.find("lies outside what the model was built from"), std::string::npos) << profile.summary.screening;
  {
    fs::copy(profile.folder, dir() / "outlier_profile", fs::copy_options::recursive);
    nlohmann::json summary = read_study_summary(dir() / "outlier_profile");
    summary["screening"] = "outlier (allowed): its code reaches |mu| = 16.21 (the prior is N(0, 1))";
    testing::write_text(dir() / "outlier_profile" / "summary.json", summary.dump());
    PatientReportOptions outlier;
    outlier.profile = dir() / "outlier_profile";
    outlier.out = dir() / "outlier.html";
    write_patient_report(outlier);
    const std::string page = read_file_bytes(outlier.out);
    EXPECT_LT(page.find("lies outside what the model was built from"), page.find("the norm for this age")) << "the caution comes first";
  }
  // The PDF: one or two A4 pages.
  const std::string pdf = read_file_bytes(o.pdf);
  ASSERT_EQ(pdf.rfind("%PDF", 0), 0u);
  const std::regex page(R"(/Type\s*/Page[^s])");
  const long pages = std::distance(std::sregex_iterator(pdf.begin(), pdf.end(), page), std::sregex_iterator());
  EXPECT_GE(pages, 1);
  EXPECT_LE(pages, 2);
  EXPECT_EQ(print_to_pdf(o.out, dir() / "again.pdf", "chromium"), pages);
  // The 3D view draws the face in colour and turns: the view from the front and turned by 90 degrees differ.
  std::vector<testing::PngImage> shots;
  for (const int turn : {0, 90}) {
    const fs::path shot = dir() / ("view_" + std::to_string(turn) + ".png");
    run_chromium("--window-size=1100,1000 --screenshot=" + shot.string() + " 'file://" + o.out.string() + "#turn=" + std::to_string(turn) + "'",
                 dir() / "chromium.log");
    shots.push_back(testing::read_png(shot));
    ASSERT_EQ(shots.back().width, 1100);
  }
  // The view's canvas: 440 x 400 CSS pixels below the headline (its border is 1 pixel; 60,130 to 480,500 lies inside).
  const long front = drawn_pixels(shots[0], 60, 130, 480, 500), side = drawn_pixels(shots[1], 60, 130, 480, 500);
  EXPECT_GT(front, 30000) << "the 3D view drew no face";
  EXPECT_GT(side, 20000);
  long differing = 0, coloured = 0;
  for (int y = 130; y < 500; ++y)
    for (int x = 60; x < 480; ++x) {
      const unsigned char* p = shots[0].at(x, y);
      differing += std::memcmp(p, shots[1].at(x, y), 3) != 0;
      coloured += std::max({p[0], p[1], p[2]}) - std::min({p[0], p[1], p[2]}) > 40;  // the heat map, not grey shading
    }
  EXPECT_GT(coloured, 2000) << "the face is not coloured by its deviation";
  EXPECT_GT(differing, 10000) << "the view did not turn";
  // A profile folder that is not one is refused naming it, and nothing is written.
  o.profile = dir() / ("change_" + std::to_string(kGrown));
  o.out = dir() / "wrong.html";
  o.pdf.clear();
  const std::string wrong = testing::input_error_of([&] { write_patient_report(o); });
  EXPECT_NE(wrong.find("expected the results of `study profile`"), std::string::npos) << wrong;
  EXPECT_FALSE(fs::exists(o.out));
}

}  // namespace
}  // namespace ledvae
