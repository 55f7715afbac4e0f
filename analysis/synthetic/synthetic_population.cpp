#include "analysis/synthetic/synthetic_population.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <Eigen/Geometry>

#include "analysis/geometry/eigenbasis.h"
#include "analysis/geometry/graph.h"
#include "analysis/core/errors.h"
#include "analysis/geometry/laplacian.h"
#include "analysis/core/random.h"

namespace ledvae {
namespace {

// Eigenvector j of a region times its border fade (graph.h), scaled to peak |value| 1.
Eigen::VectorXd faded_profile(const Eigenbasis& basis, int j, const Eigen::VectorXd& fade) {
  Eigen::VectorXd field = basis.vectors.col(j).cwiseProduct(fade);
  const double peak = field.cwiseAbs().maxCoeff();
  if (peak > 0) field /= peak;
  return field;
}

// The unit projection of `direction` onto the plane normal to `normal` (another axis where they align).
Eigen::Vector3d tangent_direction(const Eigen::Vector3d& normal, const Eigen::Vector3d& direction) {
  Eigen::Vector3d t = direction - direction.dot(normal) * normal;
  if (t.norm() < 1e-6 * direction.norm()) t = normal.unitOrthogonal();
  return t.normalized();
}

// x_v <- (x_v + mean of x over v's neighbours) / 2 for the region's vertices, `iterations` times, the
// vertices outside kept at zero; then rescaled to its former peak, so the amplitude keeps its meaning.
void smooth_field_in_region(Eigen::Ref<Eigen::VectorXd> field, const std::vector<int>& vertices, const Adjacency& adjacency,
                            int iterations) {
  if (iterations <= 0) return;
  const double peak = field.reshaped(3, field.size() / 3).colwise().norm().maxCoeff();
  for (int it = 0; it < iterations; ++it) {
    const Eigen::VectorXd old = field;
    for (const int v : vertices) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int count = 0;
      // Neighbours outside the region count with their zero, so the field still fades out at the border.
      for (const int* u = adjacency.begin(v); u != adjacency.end(v); ++u) sum += old.segment<3>(3 * *u), ++count;
      if (count > 0) field.segment<3>(3 * v) = 0.5 * (old.segment<3>(3 * v) + sum / count);
    }
  }
  const double now = field.reshaped(3, field.size() / 3).colwise().norm().maxCoeff();
  if (now > 0) field *= peak / now;
}

}  // namespace

SyntheticPopulation design_population(const Template& t, const SynthOptions& o) {
  const int n = t.vertex_count(), k = o.factors_per_region, regions = t.region_count();
  if (k < 1) throw UsageError("--factors-per-region must be at least 1");
  if (o.subjects < 1) throw UsageError("--subjects must be at least 1");
  if (o.smooth_iterations < 0) throw UsageError("--smooth must not be negative");
  if (!(o.tangential >= 0)) throw UsageError("--tangential must be non-negative");
  if (!(o.region_correlation >= 0 && o.region_correlation < 1)) throw UsageError("--region-correlation must be in [0, 1)");
  if (o.fade_hops < 1) throw UsageError("--fade-hops must be at least 1");
  if (!(o.shift_fraction > 0 && o.shift_fraction < 1)) throw UsageError("--shift-fraction must be in (0, 1)");
  SyntheticPopulation p;
  p.fields = Eigen::MatrixXd::Zero(3 * static_cast<Eigen::Index>(n), regions * k);
  const Eigen::Vector3d lo = t.mesh.V.colwise().minCoeff(), hi = t.mesh.V.colwise().maxCoeff();
  const double region_peak = o.amplitude * (hi - lo).norm();
  for (int r = 0; r < regions; ++r) {
    const Region& region = t.regions()[r];
    const int size = static_cast<int>(region.feature.size());
    if (k > size - 1)
      throw InputError("region '" + region.name + "' has " + std::to_string(size) + " vertices, too few for " +
                       std::to_string(k) + " factors");
    const Eigen::VectorXd fade = border_fade(region.feature, t.adjacency, o.fade_hops);
    double a = region_peak;
    for (const RegionAmplitude& scaled : o.region_amplitudes)
      if (scaled.region == r) a *= scaled.factor;
    const bool tangential = o.tangential != 0;
    if (tangential && 2 * k > size - 1)
      throw InputError("region '" + region.name + "' has " + std::to_string(size) + " vertices, too few for " +
                       std::to_string(k) + " factors with a tangential part (" + std::to_string(2 * k) + " eigenvectors)");
    const Eigenbasis basis = laplacian_eigenbasis(kirchhoff_laplacian(region.feature, t.adjacency), tangential ? 2 * k : k);
    for (int j = 0; j < k; ++j) {
      const Eigen::VectorXd along_normal = faded_profile(basis, j, fade);
      for (int i = 0; i < size; ++i)
        p.fields.block<3, 1>(3 * region.feature[i], r * k + j) = a * along_normal[i] * t.normals.row(region.feature[i]).transpose();
      if (tangential) {
        const Eigen::VectorXd across = faded_profile(basis, k + j, fade);
        Rng rng = Rng::stream(o.seed, (1ULL << 41) + static_cast<std::uint64_t>(r * k + j));
        const Eigen::Vector3d direction(rng.normal(), rng.normal(), rng.normal());
        for (int i = 0; i < size; ++i) {
          const int v = region.feature[i];
          p.fields.block<3, 1>(3 * v, r * k + j) += a * o.tangential * across[i] * tangent_direction(t.normals.row(v).transpose(), direction);
        }
      }
      smooth_field_in_region(p.fields.col(r * k + j), region.feature, t.adjacency, o.smooth_iterations);
      p.factor_names.push_back(region.name + "_" + std::to_string(j + 1));
    }
  }
  p.factor_names.push_back("size");
  p.is_case.assign(static_cast<size_t>(o.subjects), 0);
  if (!o.shifts.empty()) {
    std::vector<int> order(static_cast<size_t>(o.subjects));
    std::iota(order.begin(), order.end(), 0);
    Rng rng = Rng::stream(o.seed, ~0ULL);
    for (int i = o.subjects - 1; i > 0; --i) std::swap(order[i], order[rng.below(static_cast<std::uint64_t>(i) + 1)]);
    const int cases = static_cast<int>(std::lround(o.shift_fraction * o.subjects));
    for (int i = 0; i < cases; ++i) p.is_case[order[i]] = 1;
  }
  p.factors.resize(o.subjects, regions * k + 1);
  p.age.resize(o.subjects);
  for (int s = 0; s < o.subjects; ++s) {
    Rng rng = Rng::stream(o.seed, static_cast<std::uint64_t>(s));
    for (int c = 0; c < regions * k + 1; ++c) p.factors(s, c) = rng.normal();
    if (o.region_correlation > 0) {
      Rng shared_rng = Rng::stream(o.seed, (1ULL << 42) + static_cast<std::uint64_t>(s));
      const double own = std::sqrt(1.0 - o.region_correlation), common = std::sqrt(o.region_correlation);
      for (int j = 0; j < k; ++j) {
        const double g = shared_rng.normal();
        for (int w = 0; w < regions; ++w) p.factors(s, w * k + j) = own * p.factors(s, w * k + j) + common * g;
      }
    }
    if (p.is_case[s])
      for (const FactorShift& shift : o.shifts) p.factors(s, shift.region * k + shift.factor) += shift.delta;
    Rng age_rng = Rng::stream(o.seed, (1ULL << 40) + static_cast<std::uint64_t>(s));
    const double standardised_age = age_rng.normal() + (p.is_case[s] ? o.age_case_shift : 0.0);
    p.age[s] = 50.0 + 10.0 * standardised_age;
    for (const FactorShift& effect : o.age_effects) p.factors(s, effect.region * k + effect.factor) += effect.delta * standardised_age;
  }
  return p;
}

Vertices synthesize_subject(const Template& t, const SyntheticPopulation& p, const SynthOptions& o, int s) {
  const int n = t.vertex_count();
  const Eigen::Index local = p.fields.cols();
  const Eigen::VectorXd offset = p.fields * p.factors.row(s).head(local).transpose();
  Vertices X = t.mesh.V + Eigen::Map<const Vertices>(offset.data(), n, 3);
  const Eigen::RowVector3d centroid = t.mesh.V.colwise().mean();
  const double scale = 1.0 + o.size_std * p.factors(s, local);
  X = ((X.rowwise() - centroid) * scale).rowwise() + centroid;
  return X;
}

}  // namespace ledvae
