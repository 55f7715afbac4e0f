#include "workflows/generation_scores.h"

#include <gtest/gtest.h>

#include "analysis/core/errors.h"
#include "analysis/core/random.h"
#include "analysis/stats/generation_metrics.h"
#include "test_support.h"

namespace ledvae {
namespace {

// Meshes in one correspondence: a sphere's vertices scaled per subject, with a little noise.
std::vector<Vertices> population(int n, double scale_low, double scale_high, std::uint64_t seed) {
  const Mesh sphere = testing::octahedron_sphere(1.0, Eigen::RowVector3d::Zero(), 2);
  Rng rng(seed);
  std::vector<Vertices> out;
  for (int i = 0; i < n; ++i) {
    Vertices v = sphere.V * (scale_low + (scale_high - scale_low) * rng.uniform());
    for (Eigen::Index k = 0; k < v.size(); ++k) v.data()[k] += 0.01 * rng.normal();
    out.push_back(v);
  }
  return out;
}

TEST(GenerationScores, EveryVertexGivesTheMetricsOfTheVerticesThemselvesInMillimetresSquared) {
  const std::vector<Vertices> refs = population(12, 1.0, 1.2, 1), samples = population(10, 1.1, 1.4, 2);
  GenerationScoreOptions o;
  o.points = 0;
  o.mm_per_unit = 10;
  o.unit = "mm";
  o.progress = false;
  const GenerationScores g = score_generation(samples, refs, o);
  std::vector<PointCloud> r, s;
  for (const Vertices& v : refs) r.push_back(v * 10.0);
  for (const Vertices& v : samples) s.push_back(v * 10.0);
  const Eigen::MatrixXd rs = chamfer_matrix(r, s, false, 1);
  EXPECT_DOUBLE_EQ(g.mmd, minimum_matching_distance(rs));
  EXPECT_DOUBLE_EQ(g.coverage, coverage(rs));
  EXPECT_DOUBLE_EQ(g.one_nna, one_nearest_neighbour_accuracy(chamfer_matrix(r, r, true, 1), rs, chamfer_matrix(s, s, true, 1)));
  normalise_to_unit_sphere(s, r);
  EXPECT_DOUBLE_EQ(g.jsd, jensen_shannon_divergence(s, r));
  EXPECT_EQ(g.chamfer_unit, "mm^2");
  // The unit scales Chamfer distances by its square and leaves the rest.
  o.mm_per_unit = 1;
  const GenerationScores raw = score_generation(samples, refs, o);
  EXPECT_NEAR(g.mmd, 100 * raw.mmd, 1e-6 * g.mmd);  // single-precision differences
  EXPECT_EQ(g.coverage, raw.coverage);
  EXPECT_NEAR(g.jsd, raw.jsd, 1e-12);
}

TEST(GenerationScores, SampledCloudsShareIndicesWithinABatchPositionSoACopyScoresZero) {
  const std::vector<Vertices> refs = population(40, 1.0, 1.5, 3);
  GenerationScoreOptions o;
  o.points = 64;
  o.progress = false;
  const GenerationScores g = score_generation(refs, refs, o);
  EXPECT_EQ(g.mmd, 0.0);
  EXPECT_EQ(g.coverage, 1.0);
  EXPECT_NEAR(g.jsd, 0.0, 1e-12);
  // The same seed, the same numbers; another seed draws other points.
  EXPECT_EQ(score_generation(population(40, 1.2, 1.6, 4), refs, o).mmd, score_generation(population(40, 1.2, 1.6, 4), refs, o).mmd);
  GenerationScoreOptions other = o;
  other.seed = 2;
  EXPECT_NE(score_generation(population(40, 1.2, 1.6, 4), refs, o).mmd, score_generation(population(40, 1.2, 1.6, 4), refs, other).mmd);
}

TEST(GenerationScores, TheReferenceProtocolWorksInRawUnitsAndNeedsEqualSets) {
  const std::vector<Vertices> refs = population(12, 1.0, 1.2, 5), samples = population(12, 1.1, 1.4, 6);
  GenerationScoreOptions o;
  o.points = 0;
  o.reference_protocol = true;
  o.mm_per_unit = 10;
  o.progress = false;
  const GenerationScores g = score_generation(samples, refs, o);
  EXPECT_EQ(g.chamfer_unit, "units^2");
  std::vector<PointCloud> r(refs.begin(), refs.end()), s(samples.begin(), samples.end());
  const Eigen::MatrixXd sr = chamfer_matrix(s, r, false, 1);
  EXPECT_DOUBLE_EQ(g.mmd, mmd_coverage_reference_protocol(sr).mmd);
  EXPECT_DOUBLE_EQ(g.jsd, jensen_shannon_divergence(s, r));  // raw coordinates, not normalised
  EXPECT_THROW(score_generation(population(11, 1, 1.2, 7), refs, o), UsageError);
}

TEST(GenerationScores, MeshesOfAnotherTopologyAreRefusedNamingTheMesh) {
  std::vector<Vertices> refs = population(4, 1.0, 1.2, 8), samples = population(4, 1.0, 1.2, 9);
  samples[2] = testing::octahedron_sphere(1.0, Eigen::RowVector3d::Zero(), 1).V;
  GenerationScoreOptions o;
  o.progress = false;
  try {
    score_generation(samples, refs, o);
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("generated mesh 3 has"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ledvae
