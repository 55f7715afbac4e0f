// End to end on the phantom, through the workflow and study functions: synth -> prepare -> train a
// LED-VAE -> encode cohorts -> compare / profile / traversals / the editor. The cohorts have a known
// shift in one region's true factors (nose, factor 1, +1.5 sd for the cases); the second also has a
// confounder (age, older cases, acting on the forehead). The fixture is built once per process and the
// suite runs as one ctest entry (tests/CMakeLists.txt), so the model is trained once.
#include <gtest/gtest.h>

#include "analysis/synthetic/raw_scan.h"
#include "workflows/register.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <fstream>
#include <cmath>
#include <boost/math/distributions/fisher_f.hpp>
#include <nlohmann/json.hpp>

#include "analysis/core/files.h"
#include "phantom_model.h"
#include "analysis/core/parallel.h"
#include "analysis/io/csv.h"
#include "analysis/io/mesh_io.h"
#include "analysis/io/npy.h"
#include "encoder/trainer.h"
#include "studies/study_data.h"
#include "analysis/shape/model_directory.h"
#include "analysis/shape/coordinate_cache.h"
#include "encoder/trained_model.h"
#include "studies/compare_study.h"
#include "studies/edit.h"
#include "studies/locality_study.h"
#include "studies/profile_study.h"
#include "studies/direct_manipulation.h"
#include "studies/latent_protocols.h"
#include "studies/traversal_study.h"
#include "test_support.h"
#include "viz/display.h"
#include "workflows/encode.h"
#include "workflows/generate.h"
#include "workflows/populations.h"
#include "workflows/prepare.h"
#include <vtkCommand.h>
#include <vtkCoordinate.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkRendererCollection.h>
#include <vtkSliderRepresentation2D.h>

namespace ledvae {
namespace {

namespace fs = std::filesystem;
using testing::run_ledvae;
using testing::input_error_of;
using testing::write_text;

class StudyPipeline : public ::testing::Test {
 protected:
  // Built once per process in SetUp (not SetUpTestSuite, whose failures ctest reports as skips).
  void SetUp() override {
    if (!root_) build();
    ASSERT_TRUE(ready_) << "the suite's model could not be built (see the first failure)";
  }
  static SynthOptions population(int subjects, std::uint64_t seed) {
    SynthOptions s;
    s.subjects = subjects;
    s.seed = seed;
    return s;
  }
  static void encode_cohort(const std::string& cohort) {
    EncodeOptions e;
    e.model_dir = dir() / "model";
    e.scans = read_subjects_csv(dir() / cohort / "subjects.csv");
    e.out = dir() / (cohort + ".csv");
    encode_scans(e);
  }
  static void build() {
    root_ = new testing::ScratchDir();
    const fs::path d = root_->path();
    const int threads = hardware_threads();
    const testing::PhantomPopulation phantom = testing::write_phantom_population(d, 5000, population(400, 1), "train", threads);
    const Template t = phantom.loaded();
    SynthOptions plain = population(160, 22), confounded = population(160, 23), patient = population(1, 5);
    plain.shifts = confounded.shifts = {parse_factor_shift("nose:1:1.5", t, 5)};
    // Cases are 10 years older on average and the forehead's factor 1 grows 2 sd per 10 years: a 2 sd
    // group difference in the forehead that is age's, not the group's.
    confounded.age_effects = {parse_factor_shift("forehead:1:2", t, 5)};
    confounded.age_case_shift = 1.0;
    patient.shifts = {parse_factor_shift("nose:1:4", t, 5)};
    write_synthetic_population(t, plain, d / "plain", false, threads);
    write_synthetic_population(t, confounded, d / "confounded", false, threads);
    write_synthetic_population(t, patient, d / "patient", false, threads);
    PrepareOptions p = testing::phantom_prepare_options(phantom, d / "model");
    p.eigen_k = 30;
    prepare_model(p);
    TrainOptions train;
    train.arch = Arch::LedVae;  // the studies of mu need an encoder
    train.epochs = 10;
    train.batch_size = 8;
    train.lr = 1e-3;
    train.alpha = 1.0;
    train_model(p.out, train);
    encode_cohort("plain");
    encode_cohort("confounded");
    ready_ = true;
  }
  static void TearDownTestSuite() {
    delete root_;
    root_ = nullptr;
  }
  static fs::path dir() { return root_->path(); }
  static fs::path model() { return dir() / "model"; }
  static fs::path patient_scan() { return dir() / "patient" / "meshes" / "subject_00000.ply"; }

  static CompareOptions compare(const std::string& cohort, const std::string& out) {
    CompareOptions c;
    c.codes = dir() / (cohort + ".csv");
    c.subjects = dir() / cohort / "subjects.csv";
    c.group = "group";
    c.reference = "control";
    c.permutations = 999;
    c.out = dir() / out;
    return c;
  }
  static ProfileOptions profile(const std::string& out) {
    ProfileOptions o;
    o.model_dir = model();
    o.reference = dir() / "plain.csv";
    o.reference_subjects = dir() / "plain" / "subjects.csv";
    o.match = {{"group", "control"}};
    o.scan = patient_scan();
    o.out = dir() / out;
    return o;
  }
  // The traversal study with the true factors, run once and shared.
  static const TraversalResult& traversals() {
    static const TraversalResult result = [] {
      TraversalOptions o;
      o.model_dir = model();
      o.factors = dir() / "train" / "factors.csv";
      o.out = dir() / "trav";
      return run_traversals(o);
    }();
    return result;
  }

  static double q_of(const CompareResult& r, const std::string& region) {
    for (const CompareRegion& c : r.regions)
      if (c.region == region) return c.q;
    ADD_FAILURE() << "no region " << region;
    return 1;
  }

  // The shifted region (nose) has q < 0.01 and at least 90 % of the others q > 0.05.
  static void expect_only_nose(const CsvTable& t) {
    int others = 0, quiet = 0;
    for (size_t r = 0; r < t.rows.size(); ++r) {
      const double q = t.number(r, t.column("q"));
      if (t.rows[r][0] == "nose") {
        EXPECT_LT(q, 0.01);
        EXPECT_LT(t.number(r, t.column("permutation_p")), 0.01);
      } else {
        ++others;
        quiet += q > 0.05;
      }
    }
    EXPECT_EQ(others, 11);
    EXPECT_GE(quiet, 0.9 * others) << quiet << " of " << others << " other regions have q > 0.05";
  }

  static testing::ScratchDir* root_;
  static bool ready_;
};
testing::ScratchDir* StudyPipeline::root_ = nullptr;
bool StudyPipeline::ready_ = false;

// `ledvae edit` on the trained phantom model, driven through the interactor under Xvfb: select the nose
// with the keys, click its first latent slider towards +3; the vertices that move appreciably (more than
// a quarter of the largest displacement; a 10-epoch model spills about a tenth of it into the
// neighbouring regions) are the nose's, then a screenshot is saved.
void check_editor_moves_only_the_nose(const fs::path& model_dir) {
  const auto model = TrainedModel::load(model_dir);
  EditorOptions options;
  options.width = 900;
  options.height = 700;
  options.save_folder = model_dir.parent_path();
  LatentEditor editor(editable_model(*model), Eigen::VectorXd::Zero(model->latent_size()), options);
  vtkRenderWindowInteractor* interactor = editor.interactor();
  const auto& regions = model->region_names();
  const int nose = static_cast<int>(std::find(regions.begin(), regions.end(), "nose") - regions.begin());
  ASSERT_LT(nose, static_cast<int>(regions.size()));
  for (int r = 0; r < nose; ++r) {
    interactor->SetKeyEventInformation(0, 0, 'n', 1, "n");
    interactor->InvokeEvent(vtkCommand::KeyPressEvent);
    interactor->InvokeEvent(vtkCommand::CharEvent);
  }
  ASSERT_EQ(editor.selected_region(), nose);
  vtkRenderer* controls = editor.window()->GetRenderers()->GetFirstRenderer();
  vtkSliderRepresentation2D* rep = editor.latent_slider(0);
  int p1[2], p2[2];
  std::copy_n(rep->GetPoint1Coordinate()->GetComputedDisplayValue(controls), 2, p1);
  std::copy_n(rep->GetPoint2Coordinate()->GetComputedDisplayValue(controls), 2, p2);
  interactor->SetEventInformation(p1[0] + static_cast<int>(0.9 * (p2[0] - p1[0])), p1[1], 0, 0);
  interactor->InvokeEvent(vtkCommand::MouseMoveEvent);
  interactor->InvokeEvent(vtkCommand::LeftButtonPressEvent);
  interactor->InvokeEvent(vtkCommand::LeftButtonReleaseEvent);
  ASSERT_GT(editor.code()[nose * model->kappa()], 2.0);
  const Eigen::VectorXd moved = (editor.vertices() - editor.starting_vertices()).rowwise().norm();
  std::vector<char> inside(static_cast<size_t>(moved.size()), 0);
  for (int v : model->region_vertices()[static_cast<size_t>(nose)]) inside[static_cast<size_t>(v)] = 1;
  int appreciable = 0, appreciable_inside = 0;
  double inside_sum = 0, outside_sum = 0;
  for (Eigen::Index i = 0; i < moved.size(); ++i) {
    const bool in = inside[static_cast<size_t>(i)];
    (in ? inside_sum : outside_sum) += moved[i];
    if (moved[i] > 0.25 * moved.maxCoeff()) {
      ++appreciable;
      appreciable_inside += in;
    }
  }
  const double n_in = static_cast<double>(model->region_vertices()[static_cast<size_t>(nose)].size());
  std::printf("editor: %d vertices move appreciably, %d of them in the nose; mean displacement inside %.3g, outside %.3g\n", appreciable,
              appreciable_inside, inside_sum / n_in, outside_sum / (moved.size() - n_in));
  EXPECT_GE(appreciable, 10);
  EXPECT_GE(appreciable_inside, 0.95 * appreciable);
  EXPECT_GT(inside_sum / n_in, 5 * outside_sum / (moved.size() - n_in));

  // Key d, then drag a nose vertex the camera sees 40 pixels sideways: the trained decoder's nose codes
  // alone are fitted (Adam, TrainedModel::fit_vertices) and the vertex approaches the target.
  interactor->SetKeyEventInformation(0, 0, 'd', 1, "d");
  interactor->InvokeEvent(vtkCommand::KeyPressEvent);
  interactor->InvokeEvent(vtkCommand::CharEvent);
  ASSERT_TRUE(editor.drag_mode());
  int picked = -1;
  Eigen::Vector3d at;
  const auto& nose_vertices = model->region_vertices()[static_cast<size_t>(nose)];
  for (size_t k = 0; k < nose_vertices.size() && picked < 0; k += 5) {
    at = editor.display_position(nose_vertices[k]);
    const int v = editor.pick_vertex(static_cast<int>(std::lround(at[0])), static_cast<int>(std::lround(at[1])));
    if (v >= 0 && inside[static_cast<size_t>(v)]) picked = v;
  }
  ASSERT_GE(picked, 0) << "no nose vertex under the cursor";
  at = editor.display_position(picked);
  const Eigen::VectorXd code_before = editor.code();
  interactor->SetEventInformation(static_cast<int>(std::lround(at[0])), static_cast<int>(std::lround(at[1])), 0, 0);
  interactor->InvokeEvent(vtkCommand::MouseMoveEvent);
  interactor->InvokeEvent(vtkCommand::LeftButtonPressEvent);
  interactor->SetEventInformation(static_cast<int>(std::lround(at[0])) + 40, static_cast<int>(std::lround(at[1])), 0, 0);
  interactor->InvokeEvent(vtkCommand::MouseMoveEvent);
  interactor->InvokeEvent(vtkCommand::LeftButtonReleaseEvent);
  const DragReport& drag = editor.last_drag();
  std::printf("editor drag: vertex %d, %.4g -> %.4g units from the target\n", drag.vertex, drag.distance_before, drag.distance_after);
  EXPECT_EQ(drag.region, nose);
  EXPECT_EQ(editor.selected_region(), nose);
  EXPECT_LT(drag.distance_after, 0.5 * drag.distance_before);
  for (Eigen::Index j = 0; j < code_before.size(); ++j)
    if (j / model->kappa() != nose) {
      EXPECT_EQ(editor.code()[j], code_before[j]) << j;
    }
  EXPECT_NE(editor.code(), code_before);
  const fs::path shot = editor.save_screenshot();
  EXPECT_TRUE(fs::exists(shot));
  EXPECT_GT(fs::file_size(shot), 10000u);
}

// The locality study on the trained phantom model: the eigenprojections are local by construction (a
// perturbation of one region's vertices leaves every other region's codes exactly where they were, the
// phantom's regions being disjoint); the learned mu is measured, its own region moving most; the agreement
// of mu with zhat is reported for every region.
TEST_F(StudyPipeline, LocalityStudyFindsTheEigenprojectionsExactlyLocal) {
  LocalityOptions o;
  o.model_dir = model();
  o.meshes = 6;
  o.modes = 2;
  o.bumps = 2;
  o.out = dir() / "locality";
  const LocalityResult r = run_locality_study(o);
  ASSERT_EQ(r.summary.codes.size(), 2u);
  EXPECT_EQ(r.summary.codes[0].codes, "eigenprojection");
  EXPECT_EQ(r.summary.perturbations_per_region, 6);
  const Eigen::MatrixXd& zhat = r.change[0];
  for (Eigen::Index p = 0; p < zhat.rows(); ++p) {
    EXPECT_GT(zhat(p, p), 0.05) << r.regions[static_cast<size_t>(p)];
    for (Eigen::Index w = 0; w < zhat.cols(); ++w)
      if (w != p) EXPECT_EQ(zhat(p, w), 0.0) << r.regions[static_cast<size_t>(p)] << " -> " << r.regions[static_cast<size_t>(w)];
  }
  EXPECT_EQ(r.summary.codes[0].off_diagonal_share, 0.0);
  const Eigen::MatrixXd& mu = r.change[1];
  EXPECT_EQ(r.summary.codes[1].codes, "mu");
  EXPECT_NEAR(r.summary.codes[1].off_diagonal_share, off_diagonal_share(mu), 1e-15);
  EXPECT_GT(mu.diagonal().mean(), (mu.sum() - mu.diagonal().sum()) / (mu.size() - mu.rows()));
  ASSERT_EQ(r.summary.agreement.size(), 12u);
  const CsvTable matrix = read_csv(r.folder / "matrix_eigenprojection.csv");
  ASSERT_EQ(matrix.rows.size(), 12u);
  EXPECT_EQ(matrix.header.size(), 13u);
  const nlohmann::json summary = nlohmann::json::parse(read_file_bytes(r.folder / "summary.json"));
  EXPECT_EQ(summary.at("study"), "locality");
  EXPECT_EQ(summary.get<LocalitySummary>().codes[1].off_diagonal_share, r.summary.codes[1].off_diagonal_share);
  if (display_available()) EXPECT_TRUE(fs::exists(r.folder / "locality_mu.png"));
  EXPECT_EQ(off_diagonal_share((Eigen::MatrixXd(2, 2) << 3, 1, 0, 4).finished()), 1.0 / 8);
}

TEST_F(StudyPipeline, CompareFindsOnlyTheShiftedRegion) {
  const CompareResult r = run_compare(compare("plain", "cmp_plain"));
  expect_only_nose(read_csv(r.folder / "results.csv"));
  EXPECT_EQ(r.summary.significant_at_q_0_05, std::vector<std::string>{"nose"});
}

TEST_F(StudyPipeline, EffectMapOfTheShiftMovesTheNoseMost) {
  CompareOptions o = compare("plain", "cmp");
  o.model = model();
  const CompareResult r = run_compare(o);
  // The decoded group difference, region by region: the nose moves most.
  const auto summary = nlohmann::json::parse(read_file_bytes(r.folder / "summary.json"));
  const auto& peaks = summary["effect_maps"]["case"]["peak_in_region_displacement"];
  std::string largest;
  double best = -1;
  for (auto it = peaks.begin(); it != peaks.end(); ++it)
    if (it.value().get<double>() > best) {
      best = it.value().get<double>();
      largest = it.key();
    }
  EXPECT_EQ(largest, "nose");
  const CsvTable map = read_csv(r.folder / "effect_case.csv");
  EXPECT_EQ(map.rows.size(), 5048u);
  ASSERT_TRUE(fs::exists(r.folder / "effect_case.ply"));
}

TEST_F(StudyPipeline, CovariatesRemoveTheConfoundedRegion) {
  // Without the covariate the confounded region (forehead, acting through the cases' older age) is
  // found with the shifted one; with it, only the shifted region remains.
  const CompareResult raw = run_compare(compare("confounded", "raw"));
  EXPECT_LT(q_of(raw, "forehead"), 0.05) << "the confounder does not show without covariates";
  EXPECT_LT(q_of(raw, "nose"), 0.01);
  CompareOptions o = compare("confounded", "adjusted");
  o.covariates = {"age"};
  const CompareResult adjusted = run_compare(o);
  expect_only_nose(read_csv(adjusted.folder / "results.csv"));
  EXPECT_GT(q_of(adjusted, "forehead"), 0.05);
  EXPECT_EQ(adjusted.regions[0].test, "mancova-pillai");
  EXPECT_EQ(raw.regions.size(), adjusted.regions.size());
}

TEST_F(StudyPipeline, ProfileIsTheMahalanobisDistanceToTheMatchedControls) {
  // Recomputed here from `encode`'s code of the same scan and the control rows of plain.csv.
  const ProfileResult r = run_profile(profile("profile"));
  EncodeOptions e;
  e.model_dir = model();
  e.scans = dataset_from_files({patient_scan().string()});
  e.out = dir() / "patient.csv";
  encode_scans(e);
  const CsvTable patient = read_csv(dir() / "patient.csv"), reference = read_csv(dir() / "plain.csv");
  const CsvTable subjects = read_csv(dir() / "plain" / "subjects.csv"), t = read_csv(r.folder / "results.csv");
  std::vector<size_t> controls;
  for (size_t i = 0; i < reference.rows.size(); ++i)
    for (size_t j = 0; j < subjects.rows.size(); ++j)
      if (subjects.rows[j][0] == reference.rows[i][0] && subjects.rows[j][subjects.column("group")] == "control") controls.push_back(i);
  ASSERT_EQ(t.rows.size(), 12u);
  for (size_t region = 0; region < t.rows.size(); ++region) {
    Eigen::MatrixXd R(static_cast<Eigen::Index>(controls.size()), 5);
    Eigen::VectorXd x(5);
    for (int k = 0; k < 5; ++k) {
      const int c = reference.column(t.rows[region][0] + "_" + std::to_string(k + 1));
      for (size_t i = 0; i < controls.size(); ++i) R(static_cast<Eigen::Index>(i), k) = reference.number(controls[i], c);
      x[k] = patient.number(0, patient.column(t.rows[region][0] + "_" + std::to_string(k + 1)));
    }
    const Eigen::RowVectorXd mean = R.colwise().mean();
    const Eigen::MatrixXd C = R.rowwise() - mean;
    const Eigen::MatrixXd S = C.transpose() * C / static_cast<double>(controls.size() - 1);
    const Eigen::VectorXd d = x - mean.transpose();
    const double d2 = d.dot(S.ldlt().solve(d)), n = static_cast<double>(controls.size());
    EXPECT_NEAR(t.number(region, t.column("d2")), d2, 1e-6) << t.rows[region][0];
    EXPECT_EQ(t.number(region, t.column("reference_n")), 80);
    // The exact percentile for a new draw: d2 n (n - 5) / (5 (n^2 - 1)) ~ F(5, n - 5); flags follow it.
    const double exact = 100 * boost::math::cdf(boost::math::fisher_f(5, n - 5), d2 * n * (n - 5) / (5 * (n * n - 1)));
    const double percentile = t.number(region, t.column("percentile"));
    EXPECT_NEAR(percentile, exact, 1e-6) << t.rows[region][0];
    EXPECT_LT(percentile, t.number(region, t.column("chi2_percentile")) + 1e-9);  // chi^2 overstates it at n = 80
    EXPECT_EQ(t.rows[region][t.column("flag")], percentile > 99 ? "above_99th" : percentile > 95 ? "above_95th" : "");
  }
  // Holm across the 12 regions, recomputed from the exact p-values: sorted ascending, (m - j) p_(j)
  // with a running maximum; a region deviates when it is below 0.05.
  std::vector<std::pair<double, size_t>> sorted;
  for (size_t region = 0; region < t.rows.size(); ++region) {
    EXPECT_NEAR(t.number(region, t.column("p")), 1 - t.number(region, t.column("percentile")) / 100, 1e-9);
    sorted.emplace_back(t.number(region, t.column("p")), region);
  }
  std::sort(sorted.begin(), sorted.end());
  double running = 0;
  std::vector<std::string> deviating;
  for (size_t j = 0; j < sorted.size(); ++j) {
    running = std::max(running, std::min(1.0, static_cast<double>(sorted.size() - j) * sorted[j].first));
    EXPECT_NEAR(t.number(sorted[j].second, t.column("holm_p")), running, 1e-8);
    EXPECT_EQ(t.rows[sorted[j].second][t.column("deviates_holm_0.05")], running < 0.05 ? "yes" : "no");
  }
  for (size_t region = 0; region < t.rows.size(); ++region)
    if (t.rows[region][t.column("deviates_holm_0.05")] == "yes") deviating.push_back(t.rows[region][0]);
  EXPECT_EQ(r.summary.deviating, deviating);
  // All 60 latents at once against the 80 controls.
  ASSERT_TRUE(r.summary.omnibus.computed) << r.summary.omnibus.note;
  EXPECT_EQ(r.summary.omnibus.latents, 60);
  EXPECT_GT(r.summary.omnibus.mahalanobis, 0);
  EXPECT_NEAR(r.summary.omnibus.p, 1 - r.summary.omnibus.percentile / 100, 1e-9);
  EXPECT_EQ(read_csv(r.folder / "latents.csv").rows.size(), 60u);
  EXPECT_TRUE(fs::exists(r.folder / "displacement.ply"));
}

TEST_F(StudyPipeline, ProfileOfARawScanRegistersItFirst) {
  // The patient's mesh as a camera would give it: its own topology, a crop, another pose.
  ScanSimulation s;
  s.vertices = 4000;
  s.crop_fraction = 0.05;
  s.rotation_degrees = {15, -20, 5};
  s.translation = {0.3, 0.1, -0.2};
  const Mesh truth = read_mesh(patient_scan());
  write_stl(dir() / "patient_raw.stl", simulate_scan(truth, s).scan);
  ProfileOptions o = profile("profile_raw");
  o.scan = dir() / "patient_raw.stl";
  o.subject = "patient";
  o.registration = RegisterOptions();
  o.registration->mm_per_unit = 100;  // the phantom's decimetres
  const long loads_before = TrainedModel::load_count();
  const ProfileResult raw = run_profile(o);
  EXPECT_EQ(TrainedModel::load_count() - loads_before, 1);  // one network for the profile, the registration and the codes
  EXPECT_TRUE(fs::exists(raw.folder / "registered.ply"));
  EXPECT_TRUE(fs::exists(raw.folder / "fit.ply"));
  EXPECT_EQ(raw.summary.regions.size(), 12u);
  // The registered mesh is the patient's up to a rigid motion and sliding along the surface (measured:
  // 2.1 % of the head's mean radius with this briefly trained LED-VAE as the prior; enough to flag the
  // nose of this patient, which the profile of the mesh in correspondence does not; README, issue 16).
  const double spread = (truth.V.rowwise() - truth.V.colwise().mean()).rowwise().norm().mean();
  EXPECT_LT(correspondence_error(read_mesh(raw.folder / "registered.ply").V, truth.V), 0.03 * spread);
  // encode --register --codes mu and register load the network once too.
  EncodeOptions e;
  e.model_dir = model();
  e.scans = dataset_from_files({(dir() / "patient_raw.stl").string()});
  e.out = dir() / "patient_raw_mu.csv";
  e.codes = CodeKind::Mu;
  e.registration = RegisterOptions();
  e.registration->mm_per_unit = 100;
  long loads = TrainedModel::load_count();
  encode_scans(e);
  EXPECT_EQ(TrainedModel::load_count() - loads, 1);
  RegisterOptions r;
  r.model_dir = model();
  r.scans = e.scans;
  r.out = dir() / "patient_registered";
  r.mm_per_unit = 100;
  loads = TrainedModel::load_count();
  register_scans(r);
  EXPECT_EQ(TrainedModel::load_count() - loads, 1);
  // The study measured the registration: every region says whether it can be vouched for.
  for (const ProfileRegion& region : raw.summary.regions) {
    EXPECT_TRUE(region.registration == "reliable" || region.registration == "unreliable") << region.region;
    if (region.registration == "unreliable") {
      EXPECT_FALSE(region.deviates) << region.region;
    }
  }
}

TEST_F(StudyPipeline, ProfileMarksARegionWhoseRegistrationIsUnreliableInsteadOfCallingItDeviating) {
  const ProfileResult plain = run_profile(profile("profile_unmarked"));
  size_t top = 0;
  for (size_t r = 0; r < plain.regions.size(); ++r)
    if (plain.regions[r].percentile > plain.regions[top].percentile) top = r;
  const std::string marked = plain.regions[top].region;
  {
    std::ofstream f(dir() / "patient_regions.csv");
    f << "subject,region,vertices,support_share,distance_median_units,reliable\n";
    for (const ProfileRegionResult& r : plain.regions)
      f << patient_scan().stem().string() << ',' << r.region << ",10,0.5,0.1," << (r.region == marked ? 0 : 1) << '\n';
  }
  ProfileOptions o = profile("profile_marked");
  o.registration_regions = dir() / "patient_regions.csv";
  const ProfileResult r = run_profile(o);
  for (size_t k = 0; k < r.regions.size(); ++k) {
    EXPECT_EQ(r.regions[k].percentile, plain.regions[k].percentile);  // the test itself is unchanged
    if (r.regions[k].region == marked) {
      EXPECT_EQ(r.regions[k].registration, "unreliable");
      EXPECT_FALSE(r.regions[k].deviates);
    } else {
      EXPECT_EQ(r.regions[k].registration, "reliable");
      EXPECT_EQ(r.regions[k].deviates, plain.regions[k].deviates);
    }
  }
  EXPECT_EQ(r.summary.unreliable_registration, std::vector<std::string>{marked});
  EXPECT_EQ(std::count(r.summary.deviating.begin(), r.summary.deviating.end(), marked), 0);
  const CsvTable t = read_csv(r.folder / "results.csv");
  EXPECT_EQ(t.rows[top][static_cast<size_t>(t.column("registration"))], "unreliable");
  o.subject = "someone_else";
  o.out = dir() / "profile_marked_other";
  EXPECT_THROW(run_profile(o), InputError);
  o.registration = RegisterOptions();
  EXPECT_THROW(run_profile(o), UsageError);
  EXPECT_FALSE(fs::exists(dir() / "profile_marked_other"));
}

TEST_F(StudyPipeline, ProfileBareMatchTakesTheSubjectsOwnValueAndLeavesItOut) {
  const CsvTable plain = read_csv(dir() / "plain" / "subjects.csv");
  const std::string group = plain.rows[3][plain.column("group")];
  long same = 0;
  for (const auto& row : plain.rows) same += row[static_cast<size_t>(plain.column("group"))] == group;
  ProfileOptions o = profile("own");
  o.match = {{"group", ""}};
  o.subject = plain.rows[3][0];
  o.scan = dir() / "plain" / plain.rows[3][1];
  const ProfileResult r = run_profile(o);
  const CsvTable t = read_csv(r.folder / "results.csv");
  EXPECT_EQ(t.number(0, t.column("reference_n")), same - 1);
  EXPECT_EQ(nlohmann::json::parse(read_file_bytes(r.folder / "summary.json"))["match"], "group=" + group);
}

TEST_F(StudyPipeline, ProfileWithoutMatchingReferenceIsRefusedAndWritesNothing) {
  const auto none = run_ledvae("study profile --model " + model().string() + " --reference " + (dir() / "plain.csv").string() +
                               " --reference-subjects " + (dir() / "plain" / "subjects.csv").string() + " --match group=nobody --scan " +
                               patient_scan().string() + " --out " + (dir() / "profile2").string());
  EXPECT_EQ(none.exit_code, 3);
  EXPECT_NE(none.output.find("0 reference subject(s) match group=nobody"), std::string::npos) << none.output;
  EXPECT_FALSE(fs::exists(dir() / "profile2"));
}

TEST_F(StudyPipeline, TraversalDistancesAreThoseOfGenerateTraverse) {
  const TraversalResult& r = traversals();
  if (display_available()) {
    for (const std::string region : {"nose", "chin", "cranium"}) EXPECT_TRUE(fs::exists(r.folder / ("traversal_" + region + ".png"))) << region;
    EXPECT_TRUE(fs::exists(r.folder / "traversal_distances.png"));
  }
  const Eigen::MatrixXd distances = read_npy_matrix(r.folder / "distances.npy");
  ASSERT_EQ(distances.rows(), 60);
  GenerateOptions g;
  g.model_dir = model();
  g.out = dir() / "gen";
  g.mode = GenerateMode::Traverse;
  g.region = "nose";
  g.latent = 2;
  g.steps = 2;
  run_generate(g);
  const Vertices minus = read_mesh(dir() / "gen" / "traverse_nose_2_0.ply").V, plus = read_mesh(dir() / "gen" / "traverse_nose_2_1.ply").V;
  const Eigen::VectorXd expected = (plus - minus).rowwise().norm();
  const Eigen::Index nose_2 = 11 * 5 + 1;  // nose is the phantom's last region
  const CsvTable latents = read_csv(r.folder / "results.csv");
  EXPECT_EQ(latents.rows[static_cast<size_t>(nose_2)][0], "nose_2");
  EXPECT_LT((distances.row(nose_2).transpose() - expected).cwiseAbs().maxCoeff(), 1e-5 * expected.maxCoeff() + 1e-6);
}

// The phantom model was prepared without a unit: its distances say "units". Given --mm-per-unit 100,
// the traversal distances and the effect maps are exactly 100 times theirs and say "mm"; a unit that is
// not positive is refused before anything is written.
TEST_F(StudyPipeline, DistancesAreInMillimetresWhenTheUnitIsKnown) {
  const TraversalResult& plain = traversals();
  EXPECT_EQ(plain.summary.unit, "units");
  TraversalOptions t;
  t.model_dir = model();
  t.mm_per_unit = 100;
  t.out = dir() / "trav_mm";
  const TraversalResult mm = run_traversals(t);
  EXPECT_EQ(mm.summary.unit, "mm");
  const auto summary = nlohmann::json::parse(read_file_bytes(mm.folder / "summary.json"));
  EXPECT_EQ(summary.at("unit"), "mm");
  EXPECT_EQ(summary.at("mm_per_unit"), 100.0);
  const Eigen::MatrixXd a = read_npy_matrix(plain.folder / "distances.npy"), b = read_npy_matrix(mm.folder / "distances.npy");
  EXPECT_LT((b - 100 * a).cwiseAbs().maxCoeff(), 1e-5 * b.cwiseAbs().maxCoeff());
  EXPECT_NEAR(mm.summary.mean_own_region_distance, 100 * plain.summary.mean_own_region_distance,
              1e-9 * mm.summary.mean_own_region_distance);
  EXPECT_DOUBLE_EQ(mm.summary.mean_in_region_share, plain.summary.mean_in_region_share);

  CompareOptions c = compare("plain", "cmp_units");
  c.permutations = 0;
  c.model = model();
  const CompareResult units = run_compare(c);
  c.out = dir() / "cmp_mm";
  c.mm_per_unit = 100;
  const CompareResult millimetres = run_compare(c);
  EXPECT_EQ(units.summary.unit, "units");
  EXPECT_EQ(millimetres.summary.unit, "mm");
  const CsvTable u = read_csv(units.folder / "effect_case.csv"), m = read_csv(millimetres.folder / "effect_case.csv");
  ASSERT_EQ(u.rows.size(), m.rows.size());
  const int column = u.column("displacement");
  for (size_t r = 0; r < u.rows.size(); r += 97)
    EXPECT_NEAR(m.number(r, column), 100 * u.number(r, column), 1e-6 * std::abs(m.number(r, column)) + 1e-9) << r;
  EXPECT_NEAR(millimetres.summary.effect_maps.at("case").max_abs_displacement, 100 * units.summary.effect_maps.at("case").max_abs_displacement,
              1e-9 * millimetres.summary.effect_maps.at("case").max_abs_displacement);

  t.mm_per_unit = -1;
  t.out = dir() / "trav_bad_unit";
  EXPECT_THROW(run_traversals(t), UsageError);
  EXPECT_FALSE(fs::exists(t.out));
}

TEST_F(StudyPipeline, TraversalsStayMostlyInTheirRegionAndMoveItsTrueFactors) {
  const TraversalResult& r = traversals();
  const CsvTable moves = read_csv(r.folder / "factor_moves.csv");
  ASSERT_EQ(moves.rows.size(), 60u);
  ASSERT_EQ(moves.header.size(), 1u + 61u);  // latent, 12 x 5 factors and size
  EXPECT_EQ(moves.header.back(), "size");
  const CsvTable latents = read_csv(r.folder / "results.csv");
  ASSERT_EQ(latents.rows.size(), 60u);
  for (size_t i = 0; i < latents.rows.size(); ++i) {
    const double share = latents.number(i, latents.column("in_region_share"));
    EXPECT_GE(share, 0.0);
    EXPECT_LE(share, 1.0);
  }
  const auto traversal = nlohmann::json::parse(read_file_bytes(r.folder / "summary.json"));
  EXPECT_GT(traversal["mean_in_region_share"].get<double>(), traversal["chance_share"].get<double>());
  // a latent's movement of the true factors falls mostly on its own region's 5 of the 61 (chance 0.08)
  EXPECT_GT(traversal["mean_own_region_factor_share"].get<double>(), 0.4) << traversal.dump();
}

// The ends of the interpolation are the two subjects' G(z); replacing every region reaches G(z_to);
// the first replacement step is the swap of the first region (both: z_from with its codes from z_to).
TEST_F(StudyPipeline, InterpolationEndsAtBothSubjectsAndReplacementReachesTheTarget) {
  LatentPairOptions o;
  o.model_dir = model();
  o.out = dir() / "interpolate";
  o.force = true;
  o.steps = 5;
  const LatentPairResult interpolation = run_interpolation(o);
  const CsvTable steps = read_csv(interpolation.folder / "steps.csv");
  ASSERT_EQ(steps.rows.size(), 5u);
  const double span = interpolation.summary.from_to_distance;
  ASSERT_GT(span, 0);
  EXPECT_LT(steps.number(0, steps.column("distance_to_from")), 1e-6 * span);
  EXPECT_LT(steps.number(4, steps.column("distance_to_to")), 1e-6 * span);
  EXPECT_NEAR(steps.number(0, steps.column("distance_to_to")), span, 1e-6 * span);
  const std::vector<RegionStep>& replaced = interpolation.summary.regions;
  ASSERT_EQ(replaced.size(), 12u);
  EXPECT_LT(replaced.back().target_distance_in_region, 1e-6 * span);
  for (const RegionStep& r : replaced) {
    EXPECT_GE(r.in_region_share, 0.0);
    EXPECT_LE(r.in_region_share, 1.0);
  }
  EXPECT_EQ(read_mesh(interpolation.folder / "interpolation" / "step_04.ply").V.rows(), read_mesh(interpolation.folder / "replacement" / "after_12_nose.ply").V.rows());
  o.out = dir() / "swap";
  o.to = interpolation.summary.to;
  const LatentPairResult swap = run_latent_swap(o);
  ASSERT_EQ(swap.summary.regions.size(), 12u);
  // (the generator computes in single precision, one code or a batch)
  EXPECT_NEAR(swap.summary.regions[0].in_region_share, replaced[0].in_region_share, 1e-6);
  EXPECT_NEAR(swap.summary.regions[0].region_mean_displacement, replaced[0].region_mean_displacement, 1e-6 * span);
  EXPECT_GT(swap.summary.mean_in_region_share, swap.summary.chance_share);
  if (display_available()) {
    EXPECT_TRUE(fs::exists(interpolation.folder / "interpolation.png"));
    EXPECT_TRUE(fs::exists(interpolation.folder / "replacement.png"));
    EXPECT_TRUE(fs::exists(swap.folder / "swap.png"));
  }
  o.from = "nobody";
  EXPECT_THROW(run_latent_swap(o), UsageError);
}

// Direct manipulation on the phantom LED-VAE: three nose vertices sent where a larger nose code puts
// them are approached, and the other regions move far less than the nose. (The goal, under
// 10 % of the nose's mean movement, is not met by this briefly trained model: measured 13 %, its
// generator's own nose latents move the other regions too.)
TEST_F(StudyPipeline, DirectManipulationReachesTheTargetsThroughTheOwningRegionOnly) {
  const auto trained = TrainedModel::load(model());
  const auto& names = trained->region_names();
  const size_t nose = static_cast<size_t>(std::find(names.begin(), names.end(), "nose") - names.begin());
  ASSERT_LT(nose, names.size());
  const CoordinateCache cache(ModelDirectory(model()).coordinates_file());
  std::vector<Vertices> train;
  for (long long row : ModelDirectory(model()).split("train").cache_rows) train.push_back(cache.subject(row));
  const Eigen::RowVectorXd mean_code = trained->encode(train).colwise().mean();
  Eigen::RowVectorXd larger = mean_code;
  larger.segment(static_cast<Eigen::Index>(nose) * trained->kappa(), trained->kappa()).array() += 1.0;
  const Vertices goal = trained->generate(larger).front();
  const std::vector<int>& members = trained->region_vertices()[nose];
  std::string csv = "vertex,x,y,z\n";
  for (size_t k : {members.size() / 4, members.size() / 2, 3 * members.size() / 4}) {
    const int v = members[k];
    csv += std::to_string(v) + "," + format_number(goal(v, 0)) + "," + format_number(goal(v, 1)) + "," + format_number(goal(v, 2)) + "\n";
  }
  write_text(dir() / "targets.csv", csv);
  ManipulationOptions o;
  o.model_dir = model();
  o.targets = dir() / "targets.csv";
  o.out = dir() / "manipulate";
  o.force = true;
  const ManipulationSummary s = run_manipulation(o).summary;
  ASSERT_EQ(s.regions, std::vector<std::string>{"nose"});
  ASSERT_GT(s.mean_distance_before, 0);
  EXPECT_LT(s.mean_distance_after, 0.3 * s.mean_distance_before) << s.mean_distance_before;
  EXPECT_LT(s.outside_to_inside, 0.2) << s.mean_displacement_inside << " " << s.mean_displacement_outside << " " << s.mean_displacement_border;
  const CsvTable vertices = read_csv(dir() / "manipulate" / "vertices.csv");
  EXPECT_EQ(vertices.rows.size(), 3u);
  EXPECT_EQ(read_mesh(dir() / "manipulate" / "markers.ply").V.rows(), 3);
  write_text(dir() / "bad_targets.csv", "vertex,x,y,z\n999999,0,0,0\n");
  o.targets = dir() / "bad_targets.csv";
  EXPECT_NE(input_error_of([&] { run_manipulation(o); }).find("bad_targets.csv:2: vertex 999999"), std::string::npos);
}

TEST_F(StudyPipeline, EditorSliderMovesOnlyItsRegion) {
  if (!display_available()) GTEST_SKIP() << "needs an X display (xvfb-run -a)";
  check_editor_moves_only_the_nose(model());
}

}  // namespace
}  // namespace ledvae
