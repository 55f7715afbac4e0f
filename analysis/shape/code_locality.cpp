#include "analysis/shape/code_locality.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "analysis/core/random.h"
#include "analysis/geometry/graph.h"

namespace ledvae {

double off_diagonal_share(const Eigen::MatrixXd& change) {
  double off = 0;
  for (Eigen::Index p = 0; p < change.rows(); ++p)
    for (Eigen::Index w = 0; w < change.cols(); ++w)
      if (p != w) off += change(p, w);
  const double total = off + change.diagonal().sum();
  return total > 0 ? off / total : 0.0;
}

namespace {

// A perturbation of one region: displacements of its vertices (N_w x 3, raw units, border-faded).
struct RegionPerturbations {
  std::vector<Vertices> displacements;
};

// The region's training displacements X - M (n x 3 N_w, rows in training order, xyz interleaved).
Eigen::MatrixXd region_training_displacements(const CoordinateCache& cache, const std::vector<long long>& rows,
                                              const Vertices& mean, const std::vector<int>& vertices) {
  Eigen::MatrixXd d(static_cast<Eigen::Index>(rows.size()), 3 * static_cast<Eigen::Index>(vertices.size()));
  for (size_t s = 0; s < rows.size(); ++s) {
    const float* x = cache.subject_data(rows[s]);
    for (size_t i = 0; i < vertices.size(); ++i)
      for (int c = 0; c < 3; ++c)
        d(static_cast<Eigen::Index>(s), static_cast<Eigen::Index>(3 * i + c)) =
            static_cast<double>(x[static_cast<size_t>(vertices[i]) * 3 + c]) - mean(vertices[i], c);
  }
  return d;
}

// The first `modes` principal directions of the rows of d (unit, 3 N_w) times their standard deviation,
// through the n x n Gram matrix; signs fixed so that the largest |entry| is positive.
std::vector<Eigen::VectorXd> scaled_principal_modes(Eigen::MatrixXd d, int modes) {
  d.rowwise() -= d.colwise().mean();
  const double n = static_cast<double>(d.rows());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(d * d.transpose() / (n - 1));
  std::vector<Eigen::VectorXd> out;
  for (int k = 0; k < modes && k < d.rows(); ++k) {
    const Eigen::Index col = d.rows() - 1 - k;  // ascending eigenvalues
    const double variance = eig.eigenvalues()[col];
    if (!(variance > 0)) break;
    Eigen::VectorXd v = d.transpose() * eig.eigenvectors().col(col);
    v.normalize();
    Eigen::Index at = 0;
    v.cwiseAbs().maxCoeff(&at);
    if (v[at] < 0) v = -v;
    out.push_back(v * std::sqrt(variance));
  }
  return out;
}

Vertices faded(const Eigen::VectorXd& interleaved, const Eigen::VectorXd& fade) {
  Vertices d(fade.size(), 3);
  for (Eigen::Index i = 0; i < fade.size(); ++i) d.row(i) = interleaved.segment<3>(3 * i).transpose() * fade[i];
  return d;
}

double rms(const Vertices& d) { return std::sqrt(d.rowwise().squaredNorm().mean()); }

RegionPerturbations region_perturbations(const LocalityProbe& o, const std::vector<int>& vertices, const Eigen::VectorXd& fade,
                                         const Eigen::MatrixXd& training, const Vertices& template_vertices, const Vertices& normals,
                                         int region_index) {
  RegionPerturbations p;
  const std::vector<Eigen::VectorXd> modes = scaled_principal_modes(training, o.modes);
  for (const Eigen::VectorXd& m : modes) {
    p.displacements.push_back(faded(m, fade));
    p.displacements.push_back(-p.displacements.back());
  }
  const double target_rms = p.displacements.empty() ? 0.0 : rms(p.displacements.front());
  Vertices points(static_cast<Eigen::Index>(vertices.size()), 3);
  for (size_t i = 0; i < vertices.size(); ++i) points.row(static_cast<Eigen::Index>(i)) = template_vertices.row(vertices[i]);
  const Eigen::RowVector3d centroid = points.colwise().mean();
  const double radius = 0.5 * std::sqrt((points.rowwise() - centroid).rowwise().squaredNorm().mean());
  Rng rng = Rng::stream(o.seed, static_cast<std::uint64_t>(region_index));
  for (int b = 0; b < o.bumps && target_rms > 0 && radius > 0; ++b) {
    const Eigen::Index centre = static_cast<Eigen::Index>(rng.below(vertices.size()));
    const double sign = rng.below(2) ? 1.0 : -1.0;
    Vertices d(points.rows(), 3);
    for (Eigen::Index i = 0; i < points.rows(); ++i) {
      const double r2 = (points.row(i) - points.row(centre)).squaredNorm();
      d.row(i) = normals.row(vertices[static_cast<size_t>(i)]) * (sign * std::exp(-0.5 * r2 / (radius * radius)) * fade[i]);
    }
    const double size = rms(d);
    if (size > 0) p.displacements.push_back(d * (target_rms / size));
  }
  return p;
}

Eigen::RowVectorXd column_sd(const Eigen::MatrixXd& codes) {
  const Eigen::MatrixXd centred = codes.rowwise() - codes.colwise().mean();
  return (centred.colwise().squaredNorm() / std::max<double>(1.0, static_cast<double>(codes.rows() - 1))).cwiseSqrt();
}

}  // namespace

CodeLocality measure_code_locality(const PreparedModel& model, const CoordinateCache& cache, const std::vector<long long>& train_rows,
                                   const std::vector<Vertices>& reference, const std::vector<MeshEncoder>& encoders, int kappa,
                                   const LocalityProbe& probe, const std::function<void()>& on_region) {
  CodeLocality result;
  std::vector<Eigen::RowVectorXd> sd;
  for (const MeshEncoder& encode : encoders) {
    result.codes.push_back(encode(reference));
    sd.push_back(column_sd(result.codes.back()).cwiseMax(1e-12));
  }
  result.meshes = std::min<int>(probe.meshes, static_cast<int>(reference.size()));
  const Mesh& tmpl = model.hierarchy.meshes.at(0);
  const Adjacency adjacency = adjacency_from_edges(unique_edges(tmpl.F), tmpl.vertex_count());
  const int regions = static_cast<int>(model.region_names.size());
  result.change.assign(encoders.size(), Eigen::MatrixXd::Zero(regions, regions));
  for (int p = 0; p < regions; ++p) {
    const std::vector<int>& vertices = model.local_bases[static_cast<size_t>(p)].vertices;
    const RegionPerturbations perturbations =
        region_perturbations(probe, vertices, border_fade(vertices, adjacency, probe.fade_hops),
                             region_training_displacements(cache, train_rows, model.mean, vertices), tmpl.V, model.normals, p);
    result.perturbations_per_region = static_cast<int>(perturbations.displacements.size());
    std::vector<Vertices> moved;
    std::vector<int> source;  // reference mesh of each moved mesh
    for (int m = 0; m < result.meshes; ++m)
      for (const Vertices& d : perturbations.displacements) {
        Vertices x = reference[static_cast<size_t>(m)];
        for (size_t i = 0; i < vertices.size(); ++i) x.row(vertices[i]) += d.row(static_cast<Eigen::Index>(i));
        moved.push_back(std::move(x));
        source.push_back(m);
      }
    for (size_t k = 0; k < encoders.size(); ++k) {
      const Eigen::MatrixXd codes = encoders[k](moved);
      Eigen::RowVectorXd mean_change = Eigen::RowVectorXd::Zero(codes.cols());
      for (Eigen::Index i = 0; i < codes.rows(); ++i)
        mean_change += (codes.row(i) - result.codes[k].row(source[static_cast<size_t>(i)])).cwiseAbs().cwiseQuotient(sd[k]);
      mean_change /= static_cast<double>(std::max<Eigen::Index>(1, codes.rows()));
      for (int w = 0; w < regions; ++w) result.change[k](p, w) = mean_change.segment(static_cast<Eigen::Index>(w) * kappa, kappa).mean();
    }
    if (on_region) on_region();
  }
  return result;
}

}  // namespace ledvae
