#include "analysis/stats/generation_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>

#include "analysis/core/errors.h"
#include "analysis/core/parallel.h"
#include "analysis/geometry/point_grid.h"

namespace ledvae {

namespace {

double chamfer_grids(const PointGrid& a, const PointGrid& b) {
  return a.sum_nearest_squared(b) / static_cast<double>(a.size()) + b.sum_nearest_squared(a) / static_cast<double>(b.size());
}

std::vector<PointGrid> to_grids(const std::vector<PointCloud>& clouds, const GridFrame& frame, int threads) {
  for (const PointCloud& c : clouds)
    if (c.rows() == 0) throw UsageError("Chamfer distance of an empty point cloud");
  std::vector<std::optional<PointGrid>> built(clouds.size());
  parallel_for(static_cast<long long>(clouds.size()), threads,
               [&](long long i) { built[static_cast<size_t>(i)].emplace(clouds[static_cast<size_t>(i)], frame); });
  std::vector<PointGrid> out;
  out.reserve(clouds.size());
  for (auto& g : built) out.push_back(std::move(*g));
  return out;
}

GridFrame frame_of(const std::vector<PointCloud>& a, const std::vector<PointCloud>& b) {
  std::vector<const Vertices*> all;
  for (const auto* set : {&a, &b})
    for (const PointCloud& c : *set) all.push_back(&c);
  return shared_grid_frame(all);
}

// Index of the smallest entry of a row or column (the first on ties).
Eigen::Index argmin_of(const Eigen::Ref<const Eigen::VectorXd>& v) {
  Eigen::Index at = 0;
  v.minCoeff(&at);
  return at;
}

void require_nonempty(const Eigen::MatrixXd& m, const char* what) {
  if (m.rows() == 0 || m.cols() == 0) throw UsageError(std::string(what) + ": an empty set of point clouds");
}

double knn_accuracy(const Eigen::MatrixXd& ref_by_ref, const Eigen::MatrixXd& top_right, const Eigen::MatrixXd& sample_by_sample) {
  const Eigen::Index nr = ref_by_ref.rows(), ns = sample_by_sample.rows();
  if (ref_by_ref.cols() != nr || sample_by_sample.cols() != ns || top_right.rows() != nr || top_right.cols() != ns)
    throw UsageError("1-NNA: the distance matrices' shapes do not fit together");
  Eigen::MatrixXd all(nr + ns, nr + ns);
  all << ref_by_ref, top_right, top_right.transpose(), sample_by_sample;
  all.diagonal().setConstant(std::numeric_limits<double>::infinity());
  long correct = 0;
  for (Eigen::Index i = 0; i < all.rows(); ++i) {
    const bool is_reference = i < nr;
    const bool nearest_is_reference = argmin_of(all.row(i).transpose()) < nr;
    correct += is_reference == nearest_is_reference;
  }
  return static_cast<double>(correct) / static_cast<double>(all.rows());
}

}  // namespace

double chamfer_distance(const PointCloud& a, const PointCloud& b) {
  if (a.rows() == 0 || b.rows() == 0) throw UsageError("Chamfer distance of an empty point cloud");
  const GridFrame frame = shared_grid_frame({&a, &b});
  return chamfer_grids(PointGrid(a, frame), PointGrid(b, frame));
}

Eigen::MatrixXd chamfer_matrix(const std::vector<PointCloud>& rows, const std::vector<PointCloud>& cols, bool symmetric,
                               int threads, const std::function<void()>& tick) {
  if (symmetric && rows.size() != cols.size()) throw UsageError("a symmetric Chamfer matrix needs one set");
  const GridFrame frame = frame_of(rows, symmetric ? std::vector<PointCloud>{} : cols);
  const std::vector<PointGrid> r = to_grids(rows, frame, threads);
  const std::vector<PointGrid> c = symmetric ? std::vector<PointGrid>{} : to_grids(cols, frame, threads);
  const std::vector<PointGrid>& columns = symmetric ? r : c;
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(cols.size()));
  parallel_for(static_cast<long long>(rows.size()), threads, [&](long long i) {
    for (size_t j = symmetric ? static_cast<size_t>(i) + 1 : 0; j < columns.size(); ++j)
      out(i, static_cast<Eigen::Index>(j)) = chamfer_grids(r[static_cast<size_t>(i)], columns[j]);
    if (tick) tick();
  });
  if (symmetric) out.triangularView<Eigen::StrictlyLower>() = out.transpose().triangularView<Eigen::StrictlyLower>();
  return out;
}

double minimum_matching_distance(const Eigen::MatrixXd& ref_by_sample) {
  require_nonempty(ref_by_sample, "MMD");
  return ref_by_sample.rowwise().minCoeff().mean();
}

double coverage(const Eigen::MatrixXd& ref_by_sample) {
  require_nonempty(ref_by_sample, "COV");
  std::set<Eigen::Index> matched;
  for (Eigen::Index s = 0; s < ref_by_sample.cols(); ++s) matched.insert(argmin_of(ref_by_sample.col(s)));
  return static_cast<double>(matched.size()) / static_cast<double>(ref_by_sample.rows());
}

double one_nearest_neighbour_accuracy(const Eigen::MatrixXd& ref_by_ref, const Eigen::MatrixXd& ref_by_sample,
                                      const Eigen::MatrixXd& sample_by_sample) {
  return knn_accuracy(ref_by_ref, ref_by_sample, sample_by_sample);
}

ReferenceMmdCov mmd_coverage_reference_protocol(const Eigen::MatrixXd& sample_by_ref) {
  require_nonempty(sample_by_ref, "MMD/COV");
  ReferenceMmdCov out;
  out.mmd = sample_by_ref.rowwise().minCoeff().mean();
  std::set<Eigen::Index> matched;
  for (Eigen::Index r = 0; r < sample_by_ref.cols(); ++r) matched.insert(argmin_of(sample_by_ref.col(r)));
  out.coverage = static_cast<double>(matched.size()) / static_cast<double>(sample_by_ref.cols());
  return out;
}

double one_nearest_neighbour_accuracy_reference_protocol(const Eigen::MatrixXd& ref_by_ref, const Eigen::MatrixXd& sample_by_ref,
                                                         const Eigen::MatrixXd& sample_by_sample) {
  if (sample_by_ref.rows() != sample_by_ref.cols())
    throw UsageError("the reference protocol's 1-NNA needs as many samples as references (its cross block is transposed)");
  return knn_accuracy(ref_by_ref, sample_by_ref, sample_by_sample);
}

namespace {

// The kept cells of the JSD grid and the nearest one to any point.
class SphereGrid {
 public:
  explicit SphereGrid(int resolution) : n_(resolution), spacing_(1.0 / (resolution - 1)) {
    index_.assign(static_cast<size_t>(n_) * n_ * n_, -1);
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < n_; ++j)
        for (int k = 0; k < n_; ++k)
          if (centre(i, j, k).norm() <= 0.5) {
            index_[flat(i, j, k)] = static_cast<int>(centres_.size());
            centres_.push_back(centre(i, j, k));
          }
    // A kept cell is the nearest kept one to a point whose nearest grid point is not kept only if one
    // of its six neighbours is not kept (else the neighbour towards the point is nearer), so those
    // points search this shell alone.
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < n_; ++j)
        for (int k = 0; k < n_; ++k)
          if (kept(i, j, k) && (!kept(i - 1, j, k) || !kept(i + 1, j, k) || !kept(i, j - 1, k) || !kept(i, j + 1, k) ||
                                !kept(i, j, k - 1) || !kept(i, j, k + 1)))
            shell_.push_back(index_[flat(i, j, k)]);
  }
  size_t cells() const { return centres_.size(); }
  int nearest(const Eigen::RowVector3d& p) const {
    int g[3];
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      g[a] = static_cast<int>(std::lround((p[a] + 0.5) / spacing_));
      inside = inside && g[a] >= 0 && g[a] < n_;
    }
    if (inside && kept(g[0], g[1], g[2])) return index_[flat(g[0], g[1], g[2])];
    int best = shell_.front();
    double best_distance = std::numeric_limits<double>::infinity();
    for (int cell : shell_) {
      const double d = (centres_[static_cast<size_t>(cell)] - p).squaredNorm();
      if (d < best_distance) best_distance = d, best = cell;
    }
    return best;
  }

 private:
  Eigen::RowVector3d centre(int i, int j, int k) const { return {i * spacing_ - 0.5, j * spacing_ - 0.5, k * spacing_ - 0.5}; }
  size_t flat(int i, int j, int k) const { return (static_cast<size_t>(i) * n_ + j) * n_ + k; }
  bool kept(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < n_ && j < n_ && k < n_ && index_[flat(i, j, k)] >= 0;
  }
  int n_;
  double spacing_;
  std::vector<int> index_;
  std::vector<Eigen::RowVector3d> centres_;
  std::vector<int> shell_;
};

Eigen::VectorXd occupancy(const std::vector<PointCloud>& clouds, const SphereGrid& grid) {
  Eigen::VectorXd counts = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(grid.cells()));
  for (const PointCloud& cloud : clouds)
    for (Eigen::Index p = 0; p < cloud.rows(); ++p) counts[grid.nearest(cloud.row(p))] += 1;
  if (counts.sum() == 0) throw UsageError("JSD of sets without points");
  return counts / counts.sum();
}

double entropy_bits(const Eigen::VectorXd& p) {
  double h = 0;
  for (Eigen::Index i = 0; i < p.size(); ++i)
    if (p[i] > 0) h -= p[i] * std::log2(p[i]);
  return h;
}

}  // namespace

double jensen_shannon_divergence(const std::vector<PointCloud>& samples, const std::vector<PointCloud>& references, int resolution) {
  if (resolution < 2) throw UsageError("the JSD grid needs a resolution of at least 2");
  const SphereGrid grid(resolution);
  const Eigen::VectorXd p = occupancy(samples, grid), q = occupancy(references, grid);
  return std::max(0.0, entropy_bits(0.5 * (p + q)) - 0.5 * (entropy_bits(p) + entropy_bits(q)));
}

void normalise_to_unit_sphere(std::vector<PointCloud>& samples, std::vector<PointCloud>& references) {
  Eigen::RowVector3d centroid = Eigen::RowVector3d::Zero();
  double points = 0;
  for (const PointCloud& c : references) centroid += c.colwise().sum(), points += static_cast<double>(c.rows());
  if (points == 0) throw UsageError("normalising to the unit sphere: no reference points");
  centroid /= points;
  double radius = 0;
  for (const PointCloud& c : references) radius = std::max(radius, (c.rowwise() - centroid).rowwise().norm().maxCoeff());
  const double scale = radius > 0 ? 0.5 / radius : 1.0;
  for (auto* set : {&samples, &references})
    for (PointCloud& c : *set) c = (c.rowwise() - centroid) * scale;
}

}  // namespace ledvae
