// End to end on the phantom: synth -> prepare -> train a LED-VAE -> encode cohorts -> study compare /
// profile. The cohorts have a known shift in one region's true factors (nose, factor 1, +1.5 sd for the
// cases); the second also has a confounder (age, older cases, acting on the forehead).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <nlohmann/json.hpp>

#include "analysis/csv.h"
#include "analysis/files.h"
#include "analysis/mesh_io.h"
#include "analysis/npy.h"
#include "test_support.h"
#include "viz/display.h"
#include "studies/edit.h"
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

class StudyPipeline : public ::testing::Test {
 protected:
  // Built once per process in SetUp (not SetUpTestSuite, whose failures ctest reports as skips).
  void SetUp() override {
    if (!root_) build();
    ASSERT_TRUE(ready_) << "the suite's model could not be built (see the first failure)";
  }
  static void build() {
    root_ = new testing::ScratchDir();
    const fs::path d = root_->path();
    const std::string tmpl = (d / "ph" / "phantom.ply").string(), palette = (d / "ph" / "palette.csv").string();
    const std::string synth = "synth --template " + tmpl + " --palette " + palette;
    for (const std::string& command :
         {"phantom --out " + (d / "ph").string(), synth + " --subjects 400 --seed 1 --out " + (d / "train").string(),
          synth + " --subjects 160 --seed 22 --shift nose:1:1.5 --out " + (d / "plain").string(),
          synth + " --subjects 160 --seed 23 --shift nose:1:1.5 --age-effect forehead:1:1.5 --age-case-shift 0.5 --out " +
              (d / "confounded").string(),
          synth + " --subjects 1 --seed 5 --shift nose:1:4 --out " + (d / "patient").string(),
          "prepare --template " + tmpl + " --palette " + palette + " --eigen-k 30 --subjects " + (d / "train" / "subjects.csv").string() +
              " --out " + (d / "model").string(),
          "train --model " + (d / "model").string() + " --epochs 10 --batch-size 8 --lr 1e-3 --alpha 1",
          "encode --model " + (d / "model").string() + " --subjects " + (d / "plain" / "subjects.csv").string() + " --out " +
              (d / "plain.csv").string(),
          "encode --model " + (d / "model").string() + " --subjects " + (d / "confounded" / "subjects.csv").string() + " --out " +
              (d / "confounded.csv").string()}) {
      const auto r = run_ledvae(command);
      ASSERT_EQ(r.exit_code, 0) << command << "\n" << r.output;
    }
    ready_ = true;
  }
  static void TearDownTestSuite() {
    delete root_;
    root_ = nullptr;
  }
  static fs::path dir() { return root_->path(); }

  static std::string compare(const std::string& cohort, const std::string& out, const std::string& extra = "") {
    return "study compare --codes " + (dir() / (cohort + ".csv")).string() + " --subjects " + (dir() / cohort / "subjects.csv").string() +
           " --group group --reference control --permutations 999 --out " + (dir() / out).string() + " " + extra;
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

// One test (ctest runs every test in its own process, so a fixture would train once per test).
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
  const fs::path shot = editor.save_screenshot();
  EXPECT_TRUE(fs::exists(shot));
  EXPECT_GT(fs::file_size(shot), 10000u);
}

TEST_F(StudyPipeline, CompareCovariatesProfileTraversalsAndTheEditorOnATrainedPhantomModel) {
  SCOPED_TRACE("compare finds the shifted region and maps its effect");
  {
    const auto r = run_ledvae(compare("plain", "cmp", "--model " + (dir() / "model").string()));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    expect_only_nose(read_csv(dir() / "cmp" / "results.csv"));
    // The decoded group difference, region by region: the nose moves most, and outwards (+delta).
    const auto summary = nlohmann::json::parse(read_file_bytes(dir() / "cmp" / "summary.json"));
    const auto& peaks = summary["effect_maps"]["case"]["peak_in_region_displacement"];
    std::string largest;
    double best = -1;
    for (auto it = peaks.begin(); it != peaks.end(); ++it)
      if (it.value().get<double>() > best) {
        best = it.value().get<double>();
        largest = it.key();
      }
    EXPECT_EQ(largest, "nose");
    const CsvTable map = read_csv(dir() / "cmp" / "effect_case.csv");
    EXPECT_EQ(map.rows.size(), 5048u);
    ASSERT_TRUE(fs::exists(dir() / "cmp" / "effect_case.ply"));
  }
  SCOPED_TRACE("covariates remove the confounded region");
  {
    const auto without = run_ledvae(compare("confounded", "raw"));
    ASSERT_EQ(without.exit_code, 0) << without.output;
    const CsvTable raw = read_csv(dir() / "raw" / "results.csv");
    const auto with = run_ledvae(compare("confounded", "adjusted", "--covariates age"));
    ASSERT_EQ(with.exit_code, 0) << with.output;
    const CsvTable adjusted = read_csv(dir() / "adjusted" / "results.csv");
    expect_only_nose(adjusted);
    EXPECT_EQ(adjusted.rows[0][adjusted.column("test")], "mancova-pillai");
    EXPECT_EQ(raw.rows.size(), adjusted.rows.size());
  }
  SCOPED_TRACE("profile: per-region Mahalanobis against the matched controls");
  // Recomputed here from `ledvae encode`'s code of the same scan and the control rows of plain.csv.
  const std::string scan = (dir() / "patient" / "meshes" / "subject_00000.ply").string();
  const auto r = run_ledvae("study profile --model " + (dir() / "model").string() + " --reference " + (dir() / "plain.csv").string() +
                            " --reference-subjects " + (dir() / "plain" / "subjects.csv").string() + " --match group=control --scan " + scan +
                            " --out " + (dir() / "profile").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_EQ(run_ledvae("encode --model " + (dir() / "model").string() + " --out " + (dir() / "patient.csv").string() + " " + scan).exit_code, 0);
  const CsvTable patient = read_csv(dir() / "patient.csv"), reference = read_csv(dir() / "plain.csv");
  const CsvTable subjects = read_csv(dir() / "plain" / "subjects.csv"), t = read_csv(dir() / "profile" / "results.csv");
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
    EXPECT_NEAR(t.number(region, t.column("d2")), d.dot(S.ldlt().solve(d)), 1e-6) << t.rows[region][0];
    EXPECT_EQ(t.number(region, t.column("reference_n")), 80);
    const double percentile = t.number(region, t.column("chi2_percentile"));
    EXPECT_EQ(t.rows[region][t.column("flag")], percentile > 99 ? "above_99th" : percentile > 95 ? "above_95th" : "");
  }
  EXPECT_EQ(read_csv(dir() / "profile" / "latents.csv").rows.size(), 60u);
  EXPECT_TRUE(fs::exists(dir() / "profile" / "displacement.ply"));
  {
    // A bare --match column takes the --subject's own value, and the subject leaves the reference.
    const CsvTable plain = read_csv(dir() / "plain" / "subjects.csv");
    const std::string group = plain.rows[3][plain.column("group")];
    long same = 0;
    for (const auto& row : plain.rows) same += row[static_cast<size_t>(plain.column("group"))] == group;
    const auto own = run_ledvae("study profile --model " + (dir() / "model").string() + " --reference " + (dir() / "plain.csv").string() +
                                " --reference-subjects " + (dir() / "plain" / "subjects.csv").string() + " --match group --subject " +
                                plain.rows[3][0] + " --scan " + (dir() / "plain" / plain.rows[3][1]).string() + " --out " + (dir() / "own").string());
    ASSERT_EQ(own.exit_code, 0) << own.output;
    const CsvTable t = read_csv(dir() / "own" / "results.csv");
    EXPECT_EQ(t.number(0, t.column("reference_n")), same - 1);
    EXPECT_EQ(nlohmann::json::parse(read_file_bytes(dir() / "own" / "summary.json"))["match"], "group=" + group);
  }
  SCOPED_TRACE("traversals: per-latent displacement, checked against `ledvae generate --traverse`");
  const auto tr = run_ledvae("study traversals --model " + (dir() / "model").string() + " --factors " +
                             (dir() / "train" / "factors.csv").string() + " --out " + (dir() / "trav").string());
  ASSERT_EQ(tr.exit_code, 0) << tr.output;
  if (display_available()) {
    for (const std::string region : {"nose", "chin", "cranium"}) EXPECT_TRUE(fs::exists(dir() / "trav" / ("traversal_" + region + ".png"))) << region;
    EXPECT_TRUE(fs::exists(dir() / "trav" / "traversal_distances.png"));
  }
  const CsvTable moves = read_csv(dir() / "trav" / "factor_moves.csv");
  ASSERT_EQ(moves.rows.size(), 60u);
  ASSERT_EQ(moves.header.size(), 1u + 61u);  // latent, 12 x 5 factors and size
  EXPECT_EQ(moves.header.back(), "size");
  const CsvTable latents = read_csv(dir() / "trav" / "results.csv");
  ASSERT_EQ(latents.rows.size(), 60u);
  for (size_t i = 0; i < latents.rows.size(); ++i) {
    const double share = latents.number(i, latents.column("in_region_share"));
    EXPECT_GE(share, 0.0);
    EXPECT_LE(share, 1.0);
  }
  const auto traversal = nlohmann::json::parse(read_file_bytes(dir() / "trav" / "summary.json"));
  EXPECT_GT(traversal["mean_in_region_share"].get<double>(), traversal["chance_share"].get<double>());
  // a latent's movement of the true factors falls mostly on its own region's 5 of the 61 (chance 0.08)
  EXPECT_GT(traversal["mean_own_region_factor_share"].get<double>(), 0.4) << traversal.dump();
  const Eigen::MatrixXd distances = read_npy_matrix(dir() / "trav" / "distances.npy");
  ASSERT_EQ(distances.rows(), 60);
  ASSERT_EQ(run_ledvae("generate --model " + (dir() / "model").string() + " --traverse nose:2 --range -3:3 --steps 2 --out " +
                       (dir() / "gen").string()).exit_code, 0);
  const Vertices minus = read_mesh(dir() / "gen" / "traverse_nose_2_0.ply").V, plus = read_mesh(dir() / "gen" / "traverse_nose_2_1.ply").V;
  const Eigen::VectorXd expected = (plus - minus).rowwise().norm();
  const Eigen::Index nose_2 = 11 * 5 + 1;  // nose is the phantom's last region
  EXPECT_EQ(latents.rows[static_cast<size_t>(nose_2)][0], "nose_2");
  EXPECT_LT((distances.row(nose_2).transpose() - expected).cwiseAbs().maxCoeff(), 1e-5 * expected.maxCoeff() + 1e-6);
  const auto none = run_ledvae("study profile --model " + (dir() / "model").string() + " --reference " + (dir() / "plain.csv").string() +
                               " --reference-subjects " + (dir() / "plain" / "subjects.csv").string() + " --match group=nobody --scan " +
                               (dir() / "patient" / "meshes" / "subject_00000.ply").string() + " --out " + (dir() / "profile2").string());
  EXPECT_EQ(none.exit_code, 3);
  EXPECT_NE(none.output.find("0 reference subject(s) match group=nobody"), std::string::npos) << none.output;
  EXPECT_FALSE(fs::exists(dir() / "profile2"));
  if (display_available()) {
    SCOPED_TRACE("ledvae edit: a slider moves only its region");
    check_editor_moves_only_the_nose(dir() / "model");
  }
}


}  // namespace
}  // namespace ledvae
