#include <gtest/gtest.h>

#include <functional>

#include <Eigen/Geometry>
#include <map>
#include <set>

#include "analysis/io/csv.h"
#include "analysis/core/errors.h"
#include "analysis/io/mesh_io.h"
#include "analysis/io/npy.h"
#include "analysis/shape/pca_model.h"
#include "analysis/synthetic/phantom.h"
#include "analysis/core/random.h"
#include "analysis/synthetic/synthetic_population.h"
#include "analysis/shape/template.h"
#include "test_support.h"

namespace ledvae {
namespace {

TEST(Random, MersenneTwisterStreamIsTheStandardOne) {
  // The C++ standard fixes the 10000th output of mt19937_64 seeded with 5489.
  std::mt19937_64 reference;
  reference.discard(9999);
  EXPECT_EQ(reference(), 9981545732273789042ULL);
  Rng rng(1);
  double sum = 0, sum_sq = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normal();
    sum += x;
    sum_sq += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);               // 4.5 standard errors
  EXPECT_NEAR(sum_sq / n, 1.0, 0.015);
  EXPECT_NE(Rng::stream(1, 0).next(), Rng::stream(1, 1).next());
  EXPECT_EQ(Rng::stream(1, 7).next(), Rng::stream(1, 7).next());
}

TEST(Phantom, ClosedOutwardHeadWithTwelveNamedRegions) {
  const Phantom p = make_phantom(5000);
  EXPECT_EQ(p.mesh.vertex_count(), 6 * 29 * 29 + 2);
  // Closed 2-manifold: every edge in exactly two faces, Euler characteristic 2.
  std::map<std::pair<int, int>, int> directed;
  for (int f = 0; f < p.mesh.face_count(); ++f)
    for (int c = 0; c < 3; ++c) ++directed[{p.mesh.F(f, c), p.mesh.F(f, (c + 1) % 3)}];
  for (const auto& [e, n] : directed) {
    EXPECT_EQ(n, 1);
    EXPECT_EQ(directed.count({e.second, e.first}), 1u);
  }
  EXPECT_EQ(p.mesh.vertex_count() - static_cast<int>(directed.size() / 2) + p.mesh.face_count(), 2);
  // Outward orientation: positive signed volume.
  double volume = 0;
  for (int f = 0; f < p.mesh.face_count(); ++f)
    volume += p.mesh.V.row(p.mesh.F(f, 0)).dot(p.mesh.V.row(p.mesh.F(f, 1)).cross(p.mesh.V.row(p.mesh.F(f, 2)))) / 6;
  EXPECT_GT(volume, 1.0);
  Template t = make_template(p.mesh, {}, "phantom");
  EXPECT_EQ(t.region_count(), 12);
  for (const auto& r : t.regions()) EXPECT_GE(r.feature.size(), 40u);
  // Head-like proportions: taller than wide, the nose is the front-most point.
  const Eigen::RowVector3d lo = p.mesh.V.colwise().minCoeff(), hi = p.mesh.V.colwise().maxCoeff();
  EXPECT_GT(hi.y() - lo.y(), hi.x() - lo.x());
  Eigen::Index front;
  p.mesh.V.col(2).maxCoeff(&front);
  const auto& nose = p.palette[3];
  EXPECT_EQ(nose.name, "nose");
  EXPECT_EQ(p.mesh.C(front, 0), nose.rgb[0]);
}

TEST(Synth, SmoothedFieldsStayInTheirRegionKeepTheirPeakAndVaryLessAlongEdgesOverall) {
  const Phantom p = make_phantom(2000);
  const Template t = make_template(p.mesh, {}, "phantom");
  SynthOptions raw;
  raw.factors_per_region = 2;
  SynthOptions smoothed = raw;
  smoothed.smooth_iterations = 10;
  const SyntheticPopulation a = design_population(t, raw), b = design_population(t, smoothed);
  auto roughness = [&](const Eigen::VectorXd& f) {
    double sum = 0;
    for (Eigen::Index e = 0; e < t.edges.rows(); ++e) sum += (f.segment<3>(3 * t.edges(e, 0)) - f.segment<3>(3 * t.edges(e, 1))).squaredNorm();
    return sum;
  };
  auto peak = [](const Eigen::VectorXd& f) { return f.reshaped(3, f.size() / 3).colwise().norm().maxCoeff(); };
  double rough_raw = 0, rough_smoothed = 0;
  for (int r = 0; r < t.region_count(); ++r) {
    std::set<int> inside(t.regions()[r].feature.begin(), t.regions()[r].feature.end());
    for (int j = 0; j < 2; ++j) {
      const Eigen::VectorXd f = b.fields.col(2 * r + j), g = a.fields.col(2 * r + j);
      for (int v = 0; v < t.vertex_count(); ++v)
        if (!inside.count(v)) EXPECT_EQ(f.segment<3>(3 * v).norm(), 0.0);
      EXPECT_NEAR(peak(f), peak(g), 1e-12 * peak(g));
      rough_smoothed += roughness(f);
      rough_raw += roughness(g);
    }
  }
  // Brought back to the same peak, a narrow field can come out steeper; over all fields they are smoother.
  EXPECT_LT(rough_smoothed, 0.8 * rough_raw);
}

// The library refuses what `synth` refuses, naming the option.
TEST(Synth, OutOfRangeOptionsAreUsageErrors) {
  const Template t = make_template(make_phantom(2000).mesh, {}, "phantom");
  const auto message = [&](const std::function<void(SynthOptions&)>& change) {
    SynthOptions o;
    o.subjects = 3;
    o.factors_per_region = 3;
    change(o);
    try {
      design_population(t, o);
    } catch (const UsageError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message([](SynthOptions& o) { o.tangential = -1; }), "--tangential must be non-negative");
  EXPECT_EQ(message([](SynthOptions& o) { o.region_correlation = 1; }), "--region-correlation must be in [0, 1)");
  EXPECT_EQ(message([](SynthOptions& o) { o.smooth_iterations = -2; }), "--smooth must not be negative");
  EXPECT_EQ(message([](SynthOptions& o) { o.fade_hops = 0; }), "--fade-hops must be at least 1");
  EXPECT_EQ(message([](SynthOptions& o) { o.shift_fraction = 1; }), "--shift-fraction must be in (0, 1)");
  EXPECT_EQ(message([](SynthOptions&) {}), "accepted");
}

TEST(Synth, FieldsStayInTheirRegionAndFactorsAreReproducible) {
  const Phantom p = make_phantom(2000);
  const Template t = make_template(p.mesh, {}, "phantom");
  SynthOptions o;
  o.subjects = 400;
  o.seed = 5;
  o.factors_per_region = 3;
  o.shifts.push_back({2, 0, 1.5});
  const SyntheticPopulation pop = design_population(t, o);
  ASSERT_EQ(pop.fields.cols(), t.region_count() * 3);
  for (int r = 0; r < t.region_count(); ++r) {
    std::set<int> inside(t.regions()[r].feature.begin(), t.regions()[r].feature.end());
    for (int j = 0; j < 3; ++j) {
      const Eigen::VectorXd field = pop.fields.col(3 * r + j);
      double outside = 0;
      for (int v = 0; v < t.vertex_count(); ++v)
        if (!inside.count(v)) outside += field.segment<3>(3 * v).norm();
      EXPECT_EQ(outside, 0.0);
      EXPECT_GT(field.norm(), 0.0);
    }
  }
  // Half are cases; their shifted factor has mean ~1.5 more than the controls'.
  double case_mean = 0, control_mean = 0;
  int cases = 0;
  for (int s = 0; s < o.subjects; ++s) {
    (pop.is_case[s] ? case_mean : control_mean) += pop.factors(s, 6);
    cases += pop.is_case[s];
  }
  EXPECT_EQ(cases, 200);
  EXPECT_NEAR(case_mean / 200 - control_mean / 200, 1.5, 0.35);
  // The subject is the template plus the factor-weighted fields, scaled about the centroid.
  SynthOptions no_size = o;
  no_size.size_std = 0;
  const Vertices x = synthesize_subject(t, pop, no_size, 17);
  const Eigen::VectorXd expected = pop.fields * pop.factors.row(17).head(pop.fields.cols()).transpose();
  EXPECT_LT((Eigen::Map<const Eigen::VectorXd>(Vertices(x - t.mesh.V).data(), x.size()) - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(design_population(t, o).factors, pop.factors);
}

TEST(Synth, ARegionAmplitudeScalesThatRegionsFieldsOnlyAndTheSameFactorsAreDrawn) {
  const Phantom p = make_phantom(2000);
  const Template t = make_template(p.mesh, {}, "phantom");
  SynthOptions o;
  o.subjects = 20;
  o.factors_per_region = 3;
  const SyntheticPopulation plain = design_population(t, o);
  o.region_amplitudes = {{1, 0.25}, {4, 0.0}};
  const SyntheticPopulation scaled = design_population(t, o);
  EXPECT_EQ(scaled.factors, plain.factors);
  for (int r = 0; r < t.region_count(); ++r) {
    const double expected = r == 1 ? 0.25 : r == 4 ? 0.0 : 1.0;
    for (int j = 0; j < 3; ++j)
      EXPECT_LT((scaled.fields.col(3 * r + j) - expected * plain.fields.col(3 * r + j)).cwiseAbs().maxCoeff(), 1e-15) << r;
  }
}

// --region-correlation r: factor k of two regions correlates by r (a shared part per factor index),
// factors of different index stay uncorrelated, every factor keeps unit variance, and a shift is added
// to the cases after the correlation.
TEST(Synth, RegionCorrelationCouplesSameIndexFactorsOnly) {
  const Phantom p = make_phantom(2000);
  const Template t = make_template(p.mesh, {}, "phantom");
  SynthOptions o;
  o.subjects = 4000;
  o.factors_per_region = 2;
  o.region_correlation = 0.6;
  o.shifts = {{3, 0, 1.0}};
  const SyntheticPopulation pop = design_population(t, o);
  auto correlation_in = [&](const SyntheticPopulation& q, int a, int b, bool controls_only) {
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    int n = 0;
    for (int s = 0; s < o.subjects; ++s) {
      if (controls_only && q.is_case[s]) continue;
      const double x = q.factors(s, a), y = q.factors(s, b);
      sa += x; sb += y; saa += x * x; sbb += y * y; sab += x * y; ++n;
    }
    const double cov = sab / n - sa / n * sb / n;
    return cov / std::sqrt((saa / n - sa / n * sa / n) * (sbb / n - sb / n * sb / n));
  };
  auto correlation = [&](int a, int b, bool controls_only) { return correlation_in(pop, a, b, controls_only); };
  // Standard error of a correlation near 0.6 with n = 4000: about 0.01.
  EXPECT_NEAR(correlation(0 * 2 + 0, 5 * 2 + 0, false), 0.6, 0.04);
  EXPECT_NEAR(correlation(1 * 2 + 1, 7 * 2 + 1, false), 0.6, 0.04);
  EXPECT_NEAR(correlation(0 * 2 + 0, 5 * 2 + 1, false), 0.0, 0.05);
  EXPECT_NEAR(correlation(3 * 2 + 0, 5 * 2 + 0, true), 0.6, 0.05);
  double case_mean = 0, control_mean = 0;
  for (int s = 0; s < o.subjects; ++s) (pop.is_case[s] ? case_mean : control_mean) += pop.factors(s, 3 * 2) / (o.subjects / 2.0);
  EXPECT_NEAR(case_mean - control_mean, 1.0, 0.1);
  // r = 0: independent regions.
  SynthOptions independent = o;
  independent.region_correlation = 0;
  const SyntheticPopulation plain = design_population(t, independent);
  EXPECT_NEAR(correlation_in(plain, 0, 10, false), 0.0, 0.05);
}

// Without --tangential a factor moves its region along the template normals only; with R it also
// moves it across them with a pattern of its own, whose peak is R times the normal peak (both fields
// are faded eigenvectors scaled to peak 1, the tangent directions unit vectors).
TEST(Synth, TangentialPartIsPerpendicularToTheNormalsWithTheStatedPeak) {
  const Phantom p = make_phantom(2000);
  const Template t = make_template(p.mesh, {}, "phantom");
  SynthOptions o;
  o.subjects = 4;
  o.factors_per_region = 3;
  auto parts = [&](const SyntheticPopulation& pop, int column, double& normal_peak, double& tangential_peak) {
    normal_peak = tangential_peak = 0;
    for (int v = 0; v < t.vertex_count(); ++v) {
      const Eigen::Vector3d f = pop.fields.col(column).segment<3>(3 * v);
      const Eigen::Vector3d n = t.normals.row(v).transpose();
      normal_peak = std::max(normal_peak, std::abs(f.dot(n)));
      tangential_peak = std::max(tangential_peak, (f - f.dot(n) * n).norm());
    }
  };
  double normal_peak = 0, tangential_peak = 0;
  const SyntheticPopulation plain = design_population(t, o);
  parts(plain, 4, normal_peak, tangential_peak);
  EXPECT_GT(normal_peak, 0);
  EXPECT_LT(tangential_peak, 1e-12 * normal_peak);
  o.tangential = 1.9;
  const SyntheticPopulation tangential = design_population(t, o);
  parts(tangential, 4, normal_peak, tangential_peak);
  EXPECT_NEAR(tangential_peak / normal_peak, 1.9, 1e-9);
  // The tangential pattern is not the normal one scaled: sign(<d, n>)|d| of a sum of factors is then
  // not a linear function of the factors.
  Eigen::VectorXd normal_size(t.vertex_count()), tangential_size(t.vertex_count());
  for (int v = 0; v < t.vertex_count(); ++v) {
    const Eigen::Vector3d f = tangential.fields.col(4).segment<3>(3 * v);
    const Eigen::Vector3d n = t.normals.row(v).transpose();
    normal_size[v] = std::abs(f.dot(n));
    tangential_size[v] = (f - f.dot(n) * n).norm();
  }
  const Eigen::VectorXd nc = normal_size.array() - normal_size.mean(), tc = tangential_size.array() - tangential_size.mean();
  EXPECT_LT(nc.dot(tc) / (nc.norm() * tc.norm()), 0.9);
}

TEST(PcaModel, SamplesHaveTheModelsVariance) {
  testing::ScratchDir dir;
  Mesh mean;
  mean.V = Vertices::Random(4, 3);
  mean.F.resize(2, 3);
  mean.F << 0, 1, 2, 0, 2, 3;
  write_ply(dir / "mean.ply", mean, PlyWriteOptions{true, false, true, {}});
  Eigen::MatrixXd components = Eigen::MatrixXd::Zero(2, 12);
  components(0, 0) = 1;             // vertex 0, x
  components(1, 5) = components(1, 8) = std::sqrt(0.5);  // vertex 1 z and vertex 2 z
  write_npy_matrix<double>(dir / "components.npy", components);
  write_npy_matrix<double>(dir / "variances.npy", Eigen::Vector2d(4.0, 0.25), true);
  const PcaModel model = load_pca_model(dir.path());
  const int n = 20000;
  double s0 = 0, s1 = 0;
  for (int i = 0; i < n; ++i) {
    const Vertices x = sample_pca_model(model, 9, static_cast<std::uint64_t>(i), 2.0);
    const Vertices d = x - model.mean.V;
    s0 += d(0, 0) * d(0, 0);
    s1 += d(1, 2) * d(1, 2);
    EXPECT_NEAR(d(1, 2), d(2, 2), 1e-12);
    EXPECT_EQ(d(3, 1), 0.0);
  }
  EXPECT_NEAR(s0 / n, 4.0 * 4.0, 16.0 * 0.05);         // lambda s^2
  EXPECT_NEAR(s1 / n, 0.25 * 4.0 * 0.5, 0.5 * 0.05);
  write_npy_matrix<double>(dir / "variances.npy", Eigen::Vector3d(1, 1, 1), true);
  EXPECT_THROW(load_pca_model(dir.path()), InputError);
}

}  // namespace
}  // namespace ledvae
