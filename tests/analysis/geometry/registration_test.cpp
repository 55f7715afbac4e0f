#include "analysis/geometry/registration.h"

#include <gtest/gtest.h>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"
#include "analysis/shape/template.h"
#include "analysis/synthetic/phantom.h"
#include "analysis/synthetic/raw_scan.h"
#include "analysis/synthetic/synthetic_population.h"

namespace ledvae {
namespace {

// A generator that is exactly linear, G(z) = mean + sum_j z_j field_j, with the synthetic population's
// smooth per-region fields of the phantom: the truth of a fit is then known in closed form.
struct LinearModel {
  RegistrationModel model;
  Eigen::MatrixXd fields;
  Vertices mean;
};

LinearModel linear_phantom_model() {
  const Phantom p = make_phantom(3000);
  const Template t = make_template(p.mesh, {}, "phantom");
  SynthOptions o;
  o.factors_per_region = 2;
  o.amplitude = 0.03;
  const SyntheticPopulation pop = design_population(t, o);
  LinearModel m;
  m.mean = p.mesh.V;
  m.fields = pop.fields;
  m.model.template_mesh = Mesh{p.mesh.V, p.mesh.F, {}};
  m.model.latent_size = static_cast<int>(pop.fields.cols());
  const Eigen::MatrixXd fields = pop.fields;
  const Vertices mean = m.mean;
  m.model.generator = [fields, mean](const Eigen::MatrixXd& codes) {
    std::vector<Vertices> out;
    for (Eigen::Index s = 0; s < codes.rows(); ++s) {
      const Eigen::VectorXd offset = fields * codes.row(s).transpose();
      out.push_back(mean + Eigen::Map<const Vertices>(offset.data(), mean.rows(), 3));
    }
    return out;
  };
  return m;
}

double mean_vertex_distance(const Vertices& a, const Vertices& b) { return (a - b).rowwise().norm().mean(); }

TEST(RegisterScan, AReMeshedMovedScanWithHolesRecoversTheTrueCodeAndVertices) {
  const LinearModel m = linear_phantom_model();
  Rng rng(3);
  Eigen::RowVectorXd truth_code(m.model.latent_size);
  for (Eigen::Index j = 0; j < truth_code.size(); ++j) truth_code[j] = rng.normal();
  const Vertices truth = m.model.generator(truth_code).front();
  const double spread = mean_vertex_distance(truth, m.mean);
  ScanSimulation s;
  s.vertices = 8000;
  s.crop_fraction = 0.08;
  s.holes = 2;
  s.hole_radius = 0.12;
  s.rotation_degrees = {20, -25, 10};
  s.translation = {0.4, -0.1, 0.3};
  const SimulatedScan scan = simulate_scan(Mesh{truth, m.model.template_mesh.F, {}}, s);

  RegistrationOptions o;
  o.noise = 0.005;
  o.max_distance = 0.1;
  const Registration prior_then_nicp = register_scan(scan.scan, m.model, o);
  EXPECT_LT(mean_vertex_distance(prior_then_nicp.registered.V, truth), 0.1 * spread);
  EXPECT_LT((prior_then_nicp.code - truth_code).cwiseAbs().mean(), 0.25);
  EXPECT_LT(prior_then_nicp.distance_median, 0.01 * spread);
  EXPECT_GT(prior_then_nicp.support_share, 0.8);

  // Without the learned prior the surface is matched as well but the vertices slide further.
  o.stages = FitStages::NicpOnly;
  const Registration nicp_only = register_scan(scan.scan, m.model, o);
  EXPECT_GT(mean_vertex_distance(nicp_only.registered.V, truth), mean_vertex_distance(prior_then_nicp.registered.V, truth));
}

TEST(RegisterScan, TheSameScanTwiceGivesTheSameVertices) {
  const LinearModel m = linear_phantom_model();
  ScanSimulation s;
  s.vertices = 5000;
  s.rotation_degrees = {0, 30, 0};
  const SimulatedScan scan = simulate_scan(Mesh{m.mean, m.model.template_mesh.F, {}}, s);
  RegistrationOptions o;
  o.noise = 0.005;
  o.max_distance = 0.1;
  o.prior_iterations = 3;
  o.threads = 2;
  const Registration a = register_scan(scan.scan, m.model, o), b = register_scan(scan.scan, m.model, o);
  EXPECT_EQ(a.registered.V, b.registered.V);
  EXPECT_EQ(a.code, b.code);
}

TEST(RegisterScan, AScanWoundTheOtherWayIsOrientedLikeTheTemplateFirst) {
  const LinearModel m = linear_phantom_model();
  ScanSimulation s;
  s.vertices = 5000;
  s.rotation_degrees = {10, 0, 20};
  const SimulatedScan scan = simulate_scan(Mesh{m.mean, m.model.template_mesh.F, {}}, s);
  Mesh inside_out = scan.scan;
  inside_out.F.col(1).swap(inside_out.F.col(2));
  RegistrationOptions o;
  o.noise = 0.005;
  o.max_distance = 0.1;
  o.prior_iterations = 3;
  EXPECT_EQ(register_scan(inside_out, m.model, o).registered.V, register_scan(scan.scan, m.model, o).registered.V);
}

TEST(RegisterScan, APriorFitWithoutAGeneratorIsAUsageError) {
  LinearModel m = linear_phantom_model();
  m.model.generator = nullptr;
  EXPECT_THROW(register_scan(m.model.template_mesh, m.model, RegistrationOptions()), UsageError);
}

// Six landmarks at the template's extremes along each axis.
TemplateLandmarks extreme_landmarks(const Vertices& V) {
  TemplateLandmarks l;
  const char* names[3][2] = {{"right", "left"}, {"bottom", "top"}, {"back", "front"}};
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::Index low = 0, high = 0;
    V.col(axis).minCoeff(&low);
    V.col(axis).maxCoeff(&high);
    l.names.insert(l.names.end(), {names[axis][0], names[axis][1]});
    l.vertices.insert(l.vertices.end(), {static_cast<int>(low), static_cast<int>(high)});
  }
  return l;
}

TEST(RegisterScan, LandmarksFixAnUpsideDownScansPoseAndEndOnTheirVertices) {
  const LinearModel m = linear_phantom_model();
  Rng rng(4);
  Eigen::RowVectorXd truth_code(m.model.latent_size);
  for (Eigen::Index j = 0; j < truth_code.size(); ++j) truth_code[j] = rng.normal();
  const Mesh truth{m.model.generator(truth_code).front(), m.model.template_mesh.F, {}};
  const double spread = mean_vertex_distance(truth.V, m.mean);
  ScanSimulation s;
  s.vertices = 6000;
  s.rotation_degrees = {170, 150, 0};  // far outside the pose search's +-45 degree starts
  s.translation = {1.0, 2.0, -0.5};
  const SimulatedScan scan = simulate_scan(truth, s);
  const TemplateLandmarks on_template = extreme_landmarks(m.mean);
  const LandmarkPairs pairs = pair_landmarks(on_template, landmarks_on_scan(truth, scan.motion, on_template, 0.002, 9));
  ASSERT_EQ(pairs.names.size(), 6u);
  RegistrationOptions o;
  o.noise = 0.005;
  o.max_distance = 0.1;
  const Registration r = register_scan(scan.scan, m.model, o, &pairs);
  EXPECT_LT(mean_vertex_distance(r.registered.V, truth.V), 0.1 * spread);
  EXPECT_LT((r.code - truth_code).cwiseAbs().mean(), 0.25);
  EXPECT_GE(r.landmark_distance, 0);
  EXPECT_LT(r.landmark_distance, 0.1 * spread);
  EXPECT_EQ(register_scan(scan.scan, m.model, o).landmark_distance, -1);
}

TEST(RegisterScan, TwoOrCollinearLandmarksCannotFixAPoseAndAreRefused) {
  LandmarkPairs pairs;
  pairs.scan_points.resize(2, 3);
  pairs.scan_points << 0, 0, 0, 1, 0, 0;
  pairs.template_vertices = {0, 1};
  EXPECT_THROW(check_landmark_pairs(pairs), InputError);
  pairs.scan_points.resize(4, 3);
  pairs.scan_points << 0, 0, 0, 1, 1, 1, 2, 2, 2, -3, -3, -3;
  pairs.template_vertices = {0, 1, 2, 3};
  EXPECT_THROW(check_landmark_pairs(pairs), InputError);
  pairs.scan_points(3, 0) = -2;
  EXPECT_NO_THROW(check_landmark_pairs(pairs));
}

}  // namespace
}  // namespace ledvae
