#include "workflows/generation_scores.h"

#include <chrono>
#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/core/parallel.h"
#include "analysis/core/progress.h"
#include "analysis/core/random.h"
#include "analysis/io/mesh_io.h"
#include "analysis/shape/dataset.h"
#include "analysis/stats/generation_metrics.h"

namespace ledvae {

namespace {

// Clouds for both sets: position i of batch b in either set gets batch b's indices.
void sample_clouds(const std::vector<Vertices>& samples, const std::vector<Vertices>& references, const GenerationScoreOptions& o,
                   double scale, std::vector<PointCloud>& sample_clouds, std::vector<PointCloud>& reference_clouds) {
  const Eigen::Index vertices = references.front().rows();
  const size_t largest = std::max(samples.size(), references.size());
  const size_t batches = (largest + static_cast<size_t>(o.batch) - 1) / static_cast<size_t>(o.batch);
  for (size_t b = 0; b < batches; ++b) {
    std::vector<Eigen::Index> chosen;
    if (o.points > 0) {
      Rng rng = Rng::stream(o.seed, b);
      for (int p = 0; p < o.points; ++p) chosen.push_back(static_cast<Eigen::Index>(rng.below(static_cast<std::uint64_t>(vertices))));
    }
    auto take = [&](const std::vector<Vertices>& set, std::vector<PointCloud>& out) {
      for (size_t i = b * static_cast<size_t>(o.batch); i < std::min(set.size(), (b + 1) * static_cast<size_t>(o.batch)); ++i) {
        if (o.points == 0) {
          out.push_back(set[i] * scale);
          continue;
        }
        PointCloud cloud(o.points, 3);
        for (int p = 0; p < o.points; ++p) cloud.row(p) = set[i].row(chosen[static_cast<size_t>(p)]) * scale;
        out.push_back(std::move(cloud));
      }
    };
    take(samples, sample_clouds);
    take(references, reference_clouds);
  }
}

void check_sets(const std::vector<Vertices>& samples, const std::vector<Vertices>& references, const GenerationScoreOptions& o) {
  if (samples.size() < 2 || references.size() < 2) throw UsageError("generation metrics need at least two generated and two reference meshes");
  if (o.points < 0 || o.batch < 1) throw UsageError("generation metrics: points must be 0 (all) or positive, the batch positive");
  if (o.reference_protocol && samples.size() != references.size())
    throw UsageError("the reference protocol needs as many generated meshes as references (" + std::to_string(samples.size()) +
                     " against " + std::to_string(references.size()) + ")");
  const Eigen::Index n = references.front().rows();
  for (const auto* set : {&samples, &references})
    for (size_t i = 0; i < set->size(); ++i)
      if ((*set)[i].rows() != n)
        throw UsageError(std::string(set == &samples ? "generated" : "reference") + " mesh " + std::to_string(i + 1) + " has " +
                         std::to_string((*set)[i].rows()) + " vertices, the first reference " + std::to_string(n) +
                         ": generation metrics need meshes in one template's correspondence");
}

}  // namespace

GenerationScores score_generation(const std::vector<Vertices>& samples, const std::vector<Vertices>& references,
                                  const GenerationScoreOptions& o) {
  check_sets(samples, references, o);
  const auto start = std::chrono::steady_clock::now();
  const double scale = o.reference_protocol ? 1.0 : o.mm_per_unit;
  std::vector<PointCloud> s, r;
  sample_clouds(samples, references, o, scale, s, r);
  const int threads = resolve_threads(o.threads);
  ProgressBar bar("chamfer", o.progress ? static_cast<long long>(2 * r.size() + s.size()) : 0);
  auto tick = [&] { bar.advance(); };
  const Eigen::MatrixXd rr = chamfer_matrix(r, r, true, threads, tick);
  const Eigen::MatrixXd ss = chamfer_matrix(s, s, true, threads, tick);
  const Eigen::MatrixXd rs = chamfer_matrix(r, s, false, threads, tick);
  bar.finish();
  GenerationScores g;
  g.samples = static_cast<long long>(samples.size());
  g.references = static_cast<long long>(references.size());
  g.points = o.points;
  g.reference_protocol = o.reference_protocol;
  g.chamfer_unit = (o.reference_protocol ? std::string("units") : o.unit) + "^2";
  if (o.reference_protocol) {
    const Eigen::MatrixXd sr = rs.transpose();
    const ReferenceMmdCov code = mmd_coverage_reference_protocol(sr);
    g.mmd = code.mmd;
    g.coverage = code.coverage;
    g.one_nna = one_nearest_neighbour_accuracy_reference_protocol(rr, sr, ss);
  } else {
    g.mmd = minimum_matching_distance(rs);
    g.coverage = coverage(rs);
    g.one_nna = one_nearest_neighbour_accuracy(rr, rs, ss);
    normalise_to_unit_sphere(s, r);
  }
  g.one_nna_delta_percent = std::abs(g.one_nna - 0.5) * 100;
  g.jsd = jensen_shannon_divergence(s, r);
  g.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return g;
}

nlohmann::json generation_scores_json(const GenerationScores& g) {
  return {{"samples", g.samples}, {"references", g.references}, {"points", g.points == 0 ? nlohmann::json("all") : nlohmann::json(g.points)},
          {"reference_protocol", g.reference_protocol}, {"chamfer_unit", g.chamfer_unit}, {"mmd_cd", g.mmd},
          {"coverage", g.coverage}, {"one_nna", g.one_nna}, {"one_nna_delta_percent", g.one_nna_delta_percent},
          {"jsd", g.jsd}, {"seconds", g.seconds}};
}

std::vector<Vertices> read_mesh_folder_vertices(const std::filesystem::path& folder) {
  std::vector<Vertices> out;
  for (const DatasetEntry& e : list_mesh_folder(folder).entries) out.push_back(read_mesh(e.file).V);
  return out;
}

}  // namespace ledvae
