#include "workflows/pca_transfer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <map>

#include "analysis/core/errors.h"
#include "analysis/io/mesh_io.h"
#include "analysis/shape/pca_model.h"
#include "analysis/synthetic/phantom.h"
#include "test_support.h"

namespace ledvae {
namespace {

// Every triangle split into four at its edge midpoints: the same surface in another topology.
Mesh subdivided(const Mesh& m) {
  std::vector<Eigen::RowVector3d> V;
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) V.push_back(m.V.row(v));
  std::map<std::pair<int, int>, int> midpoint;
  auto middle = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    const auto found = midpoint.find(key);
    if (found != midpoint.end()) return found->second;
    V.push_back(0.5 * (m.V.row(a) + m.V.row(b)));
    return midpoint[key] = static_cast<int>(V.size()) - 1;
  };
  std::vector<Eigen::RowVector3i> F;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const int a = m.F(f, 0), b = m.F(f, 1), c = m.F(f, 2);
    const int ab = middle(a, b), bc = middle(b, c), ca = middle(c, a);
    F.push_back({a, ab, ca});
    F.push_back({ab, b, bc});
    F.push_back({ca, bc, c});
    F.push_back({ab, bc, ca});
  }
  Mesh out;
  out.V.resize(static_cast<Eigen::Index>(V.size()), 3);
  for (size_t v = 0; v < V.size(); ++v) out.V.row(static_cast<Eigen::Index>(v)) = V[v];
  out.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (size_t f = 0; f < F.size(); ++f) out.F.row(static_cast<Eigen::Index>(f)) = F[f];
  return out;
}

TEST(PcaTransfer, InterpolatesTheDisplacementsAndTurnsThemWithThePose) {
  Eigen::MatrixXd components(1, 9);
  components << 1, 0, 0,   0, 2, 0,   0, 0, 4;  // one displacement per vertex of one triangle
  const Faces F = (Faces(1, 3) << 0, 1, 2).finished();
  Alignment pose;
  pose.rotation = Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();  // x -> y, y -> -x
  pose.scale = 2;
  pose.translation << 5, 6, 7;  // moves points, never displacements
  SurfacePoint at;
  at.face = 0;
  at.barycentric << 0.2, 0.3, 0.5;
  const Eigen::MatrixXd out = interpolate_components(components, F, pose, {at});
  // sum_k b_k d_k = (0.2, 0.6, 2.0); turned by 90 degrees about z: (-0.6, 0.2, 2.0); scaled by 2.
  EXPECT_NEAR(out(0, 0), -1.2, 1e-12);
  EXPECT_NEAR(out(0, 1), 0.4, 1e-12);
  EXPECT_NEAR(out(0, 2), 4.0, 1e-12);
}

// A source model whose mean is the template's surface re-meshed (midpoint subdivision), in another pose and
// units (x 10), with affine displacement fields: barycentric interpolation of an affine field is exact, so the
// transferred components are the fields at the template's vertices, turned back into the template's frame.
TEST(PcaTransfer, CarriesAModelOfAnotherTopologyPoseAndUnitOntoTheTemplate) {
  const Mesh template_mesh = make_phantom(1500).mesh;
  const Mesh fine = subdivided(Mesh{template_mesh.V, template_mesh.F, {}});
  const Eigen::Matrix3d Q = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::RowVector3d shift(3, -2, 1);
  const double units = 10;  // source units per template unit
  PcaModel source;
  source.mean.F = fine.F;
  source.mean.V = (units * fine.V * Q.transpose()).rowwise() + shift;
  const Eigen::Matrix3d A1 = (Eigen::Matrix3d() << 0.1, 0.02, 0, 0, 0.05, 0.01, 0.03, 0, -0.04).finished();
  const Eigen::Matrix3d A2 = (Eigen::Matrix3d() << 0, 0.06, 0.02, -0.03, 0, 0.05, 0.01, 0.02, 0.08).finished();
  const Eigen::RowVector3d b1(0.5, 0, -0.2), b2(0, 0.3, 0.1);
  auto field = [](const Vertices& X, const Eigen::Matrix3d& A, const Eigen::RowVector3d& b) -> Eigen::RowVectorXd {
    const Vertices D = (X * A.transpose()).rowwise() + b;
    Eigen::RowVectorXd flat(D.size());
    for (Eigen::Index v = 0; v < D.rows(); ++v) flat.segment<3>(3 * v) = D.row(v);
    return flat;
  };
  source.components.resize(2, 3 * source.mean.V.rows());
  source.components.row(0) = field(source.mean.V, A1, b1);
  source.components.row(1) = field(source.mean.V, A2, b2);
  source.variances = Eigen::Vector2d(1, 0.25);

  PcaTransferOptions o;
  o.source_scale = 1 / units;
  o.registration.noise = 0.002;
  o.registration.max_distance = 0.05;
  const PcaTransfer t = transfer_pca_model(source, template_mesh, o);
  ASSERT_EQ(t.model.components.rows(), 2);
  ASSERT_EQ(t.model.components.cols(), 3 * template_mesh.V.rows());
  EXPECT_EQ(t.model.variances, source.variances);
  EXPECT_EQ(t.model.mean.F, template_mesh.F);
  EXPECT_GT(t.registration.support_share, 0.99);

  // The registered template lies on the same surface, so its vertices barely move.
  const double size = (template_mesh.V.rowwise() - template_mesh.V.colwise().mean()).rowwise().norm().mean();
  EXPECT_LT((t.model.mean.V - template_mesh.V).rowwise().norm().maxCoeff(), 0.02 * size);

  // Where each template vertex sits in the source frame, and the fields there, in template units and frame.
  const Vertices in_source = (units * t.model.mean.V * Q.transpose()).rowwise() + shift;
  for (int c = 0; c < 2; ++c) {
    const Eigen::RowVectorXd expected_source = field(in_source, c == 0 ? A1 : A2, c == 0 ? b1 : b2);
    double worst = 0, largest = 0;
    for (Eigen::Index v = 0; v < template_mesh.V.rows(); ++v) {
      const Eigen::RowVector3d expected = expected_source.segment<3>(3 * v) * Q / units;
      worst = std::max(worst, (t.model.components.row(c).segment<3>(3 * v) - expected).norm());
      largest = std::max(largest, expected.norm());
    }
    // Exact up to the registered vertices' distance from the surface (the field's change over it).
    EXPECT_LT(worst, 1e-3 * largest) << "component " << c;
  }
}

TEST(PcaTransfer, RefusesASourceInOtherUnits) {
  const Mesh template_mesh = make_phantom(600).mesh;
  PcaModel source;
  source.mean = Mesh{template_mesh.V * 10, template_mesh.F, {}};
  source.components = Eigen::MatrixXd::Zero(1, 3 * template_mesh.V.rows());
  source.variances = Eigen::VectorXd::Ones(1);
  EXPECT_THROW(transfer_pca_model(source, template_mesh, PcaTransferOptions{}), InputError);
}

TEST(PcaTransfer, TheCommandWritesAModelThatSampleReads) {
  testing::ScratchDir dir;
  const Mesh template_mesh = make_phantom(600).mesh;
  write_ply(dir.path() / "template.ply", template_mesh);
  PcaModel source;
  source.mean = Mesh{template_mesh.V * 10, template_mesh.F, {}};  // centimetres, template in millimetres
  source.components = Eigen::MatrixXd::Constant(1, 3 * template_mesh.V.rows(), 0.1);
  source.variances = Eigen::VectorXd::Ones(1);
  write_pca_model(dir.path() / "source", source, false);
  const std::string base = "transfer-pca --pca-model " + (dir.path() / "source").string() + " --template " +
                           (dir.path() / "template.ply").string() + " --out " + (dir.path() / "moved").string();
  EXPECT_EQ(testing::run_ledvae(base + " --mm-per-unit 1 --source-mm-per-unit 1").exit_code, 3);  // 10 x too large
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "moved"));
  const auto ok = testing::run_ledvae(base + " --mm-per-unit 1 --source-mm-per-unit 0.1");
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  const PcaModel moved = load_pca_model(dir.path() / "moved");
  EXPECT_EQ(moved.mean.V.rows(), template_mesh.V.rows());
  // A constant displacement of 0.1 source units is 0.01 template units along each axis of the source frame.
  EXPECT_NEAR(moved.components.row(0).head<3>().norm(), 0.01 * std::sqrt(3.0), 1e-9);
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "moved" / "support.csv"));
  const auto s = testing::run_ledvae("sample --pca-model " + (dir.path() / "moved").string() + " --subjects 3 --out " +
                                     (dir.path() / "samples").string());
  EXPECT_EQ(s.exit_code, 0) << s.output;
}

}  // namespace
}  // namespace ledvae
