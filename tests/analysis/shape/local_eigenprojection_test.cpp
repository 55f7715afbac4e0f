#include "analysis/shape/local_eigenprojection.h"

#include <gtest/gtest.h>

#include "analysis/geometry/laplacian.h"
#include "analysis/synthetic/phantom.h"
#include "analysis/core/random.h"
#include "analysis/shape/template.h"

namespace ledvae {
namespace {

struct Fixture {
  Template t = make_template(make_phantom(5000).mesh, {}, "phantom");
  std::vector<std::vector<int>> vertices;
  std::vector<Eigenbasis> bases;
  Fixture() {
    for (const auto& r : t.regions()) {
      vertices.push_back(r.feature);
      bases.push_back(laplacian_eigenbasis(kirchhoff_laplacian(r.feature, t.adjacency), 12));
    }
  }
  // A displacement along the template normals with per-vertex amplitudes a.
  Vertices along_normals(const Eigen::VectorXd& a) const { return t.normals.array().colwise() * a.array(); }
};

TEST(SignedDistance, SignFollowsTheNormalAndMagnitudeIsTheLength) {
  Vertices n(3, 3), d(3, 3);
  n << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  d << 3, 0, 4, -1, 0, 0, 1, 0, 0;  // +5 along, -1 against, perpendicular
  const Eigen::VectorXd sd = signed_distances(d, n);
  EXPECT_DOUBLE_EQ(sd[0], 5.0);
  EXPECT_DOUBLE_EQ(sd[1], -1.0);
  EXPECT_DOUBLE_EQ(sd[2], 0.0);  // sign(0) = 0
}

TEST(LocalEigenprojection, LinearInNormalDisplacementsAndZeroAtTheMean) {
  Fixture f;
  Rng rng(3);
  Eigen::VectorXd a(f.t.vertex_count()), b(f.t.vertex_count());
  for (int i = 0; i < a.size(); ++i) { a[i] = rng.normal(); b[i] = rng.normal(); }
  LocalEigenbasis raw;
  raw.vertices = f.vertices[0];
  raw.basis = f.bases[0].vectors;
  raw.mean = Eigen::VectorXd::Zero(12);
  raw.scale = Eigen::VectorXd::Ones(12);
  auto p = [&](const Vertices& d) { return project(raw, signed_distances(d, f.t.normals)); };
  const Eigen::VectorXd combined = p(f.along_normals(2.0 * a - 0.5 * b));
  EXPECT_LT((combined - (2.0 * p(f.along_normals(a)) - 0.5 * p(f.along_normals(b)))).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(p(Vertices::Zero(f.t.vertex_count(), 3)), Eigen::VectorXd::Zero(12));
}

TEST(LocalEigenprojection, FitStandardisesAndOrdersByVariance) {
  Fixture f;
  LocalEigenbasisFitter fitter(f.vertices, f.bases, f.t.normals);
  Rng rng(11);
  std::vector<Vertices> training;
  for (int s = 0; s < 60; ++s) {
    Eigen::VectorXd a = Eigen::VectorXd::Zero(f.t.vertex_count());
    for (size_t r = 0; r < f.vertices.size(); ++r)
      for (int j = 0; j < 12; ++j) {
        const double amplitude = rng.normal() * (0.2 + 0.1 * j);  // later eigenvectors vary more
        for (size_t i = 0; i < f.vertices[r].size(); ++i) a[f.vertices[r][i]] += amplitude * f.bases[r].vectors(i, j);
      }
    training.push_back(f.along_normals(a));
    fitter.add(training.back());
  }
  std::vector<std::string> names;
  for (const auto& r : f.t.regions()) names.push_back(r.name);
  std::vector<RegionFitReport> reports;
  ComponentSelection selection;
  const auto bases = fitter.finish(selection, names, &reports);
  for (size_t r = 0; r < bases.size(); ++r) {
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(5), sum_sq = Eigen::VectorXd::Zero(5);
    for (const auto& d : training) {
      const Eigen::VectorXd z = project(bases[r], signed_distances(d, f.t.normals));
      sum += z;
      sum_sq += z.cwiseAbs2();
    }
    const Eigen::VectorXd mean = sum / 60.0;
    const Eigen::VectorXd var = (sum_sq - 60.0 * mean.cwiseAbs2()) / 59.0;
    EXPECT_LT(mean.cwiseAbs().maxCoeff(), 1e-9) << names[r];
    EXPECT_LT((var.array() - 1.0).abs().maxCoeff(), 1e-9) << names[r];
    for (int j = 0; j + 1 < 5; ++j)
      EXPECT_GE(reports[r].component_variance[bases[r].selected[j]],
                reports[r].component_variance[bases[r].selected[j + 1]]);
    // The most variable component is ranked first among all K.
    Eigen::Index best;
    reports[r].component_variance.maxCoeff(&best);
    EXPECT_EQ(bases[r].selected[0], best);
  }
  ComponentSelection ablation;
  ablation.max_variance = false;
  ablation.standardise = false;
  const auto plain = fitter.finish(ablation, names);
  EXPECT_EQ(plain[0].selected, (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(plain[0].mean, Eigen::VectorXd::Zero(5));
  EXPECT_EQ(plain[0].scale, Eigen::VectorXd::Ones(5));
}

}  // namespace
}  // namespace ledvae

namespace ledvae {
namespace {

// xyz: the candidates are (eigenvector, coordinate) pairs. Training displacements that vary along y
// on eigenvector 2 and along z on eigenvector 5 (more) are ranked z/5 first, then y/2; each
// component projects its own coordinate.
TEST(LocalEigenprojection, XyzSelectsCoordinatesByVarianceAndProjectsEachOwn) {
  Fixture f;
  LocalEigenbasisFitter fitter(f.vertices, f.bases, f.t.normals, SignedDistance::Xyz);
  Rng rng(5);
  std::vector<Vertices> training;
  for (int s = 0; s < 40; ++s) {
    Vertices d = Vertices::Zero(f.t.vertex_count(), 3);
    for (size_t r = 0; r < f.vertices.size(); ++r) {
      const double y = rng.normal(), z = 3 * rng.normal(), x = 0.01 * rng.normal();
      for (size_t i = 0; i < f.vertices[r].size(); ++i) {
        d(f.vertices[r][i], 1) += y * f.bases[r].vectors(static_cast<Eigen::Index>(i), 2);
        d(f.vertices[r][i], 2) += z * f.bases[r].vectors(static_cast<Eigen::Index>(i), 5);
        d(f.vertices[r][i], 0) += x * f.bases[r].vectors(static_cast<Eigen::Index>(i), 7);
      }
    }
    training.push_back(d);
    fitter.add(d);
  }
  std::vector<std::string> names;
  for (const auto& r : f.t.regions()) names.push_back(r.name);
  ComponentSelection selection;
  selection.kappa = 3;
  std::vector<RegionFitReport> reports;
  const auto bases = fitter.finish(selection, names, &reports);
  for (size_t r = 0; r < bases.size(); ++r) {
    EXPECT_EQ(bases[r].selected, (std::vector<int>{5, 2, 7})) << names[r];
    EXPECT_EQ(bases[r].channels, (std::vector<int>{2, 1, 0})) << names[r];
    EXPECT_EQ(reports[r].component_variance.size(), 3 * 12);
  }
  // The raw projection of component (5, z) of a displacement is u_5 . d_z over the region.
  const Vertices& d = training[3];
  double expected = 0;
  for (size_t i = 0; i < f.vertices[0].size(); ++i) expected += f.bases[0].vectors(static_cast<Eigen::Index>(i), 5) * d(f.vertices[0][i], 2);
  const Eigen::VectorXd z = project(bases[0], displacement_field(d, f.t.normals, SignedDistance::Xyz));
  EXPECT_NEAR(z[0] * bases[0].scale[0] + bases[0].mean[0], expected, 1e-10);
  // project_all concatenates the regions in order.
  const Eigen::VectorXd all = project_all(bases, displacement_field(d, f.t.normals, SignedDistance::Xyz));
  ASSERT_EQ(all.size(), static_cast<Eigen::Index>(3 * bases.size()));
  EXPECT_EQ(all.head(3), z);
}

}  // namespace
}  // namespace ledvae

namespace ledvae {
namespace {

// A region moving along one fixed direction moves x and y in proportion: ranked by plain variance the
// x and y projections on that eigenvector would both be taken (collinear, a singular covariance);
// by residual variance the second pick is the next independent signal.
TEST(LocalEigenprojection, XyzNeverTakesTheSameSignalTwice) {
  Fixture f;
  LocalEigenbasisFitter fitter(f.vertices, f.bases, f.t.normals, SignedDistance::Xyz);
  Rng rng(9);
  for (int s = 0; s < 50; ++s) {
    Vertices d = Vertices::Zero(f.t.vertex_count(), 3);
    for (size_t r = 0; r < f.vertices.size(); ++r) {
      const double a = rng.normal(), b = 0.5 * rng.normal();
      for (size_t i = 0; i < f.vertices[r].size(); ++i) {
        const double u = f.bases[r].vectors(static_cast<Eigen::Index>(i), 2);
        d(f.vertices[r][i], 0) += 2 * a * u;
        d(f.vertices[r][i], 1) += 1.5 * a * u;
        d(f.vertices[r][i], 2) += b * f.bases[r].vectors(static_cast<Eigen::Index>(i), 4);
      }
    }
    fitter.add(d);
  }
  std::vector<std::string> names;
  for (const auto& r : f.t.regions()) names.push_back(r.name);
  ComponentSelection selection;
  selection.kappa = 2;
  for (const LocalEigenbasis& b : fitter.finish(selection, names)) {
    EXPECT_EQ(b.selected, (std::vector<int>{2, 4}));
    EXPECT_EQ(b.channels, (std::vector<int>{0, 2}));
  }
}

}  // namespace
}  // namespace ledvae
