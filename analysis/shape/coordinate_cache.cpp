#include "analysis/shape/coordinate_cache.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>

#include "analysis/core/errors.h"
#include "analysis/geometry/alignment.h"
#include "analysis/core/files.h"
#include "analysis/io/mesh_io.h"
#include "analysis/io/npy.h"
#include "analysis/core/parallel.h"
#include "analysis/core/progress.h"
#include "analysis/core/welford.h"

namespace ledvae {

void check_mesh_against_template(const Mesh& mesh, int template_vertices, const std::string& file) {
  if (mesh.vertex_count() != template_vertices)
    throw InputError(file + ": has " + std::to_string(mesh.vertex_count()) + " vertices, the template has " +
                     std::to_string(template_vertices) + " (meshes must be in correspondence with the template)");
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v)
    if (!mesh.V.row(v).allFinite())
      throw InputError(file + ": vertex " + std::to_string(v) + " has a non-finite coordinate (NaN or infinity)");
}

namespace {

VertexStatistics statistics_of(const RunningMoments& moments, int n) {
  VertexStatistics stats;
  stats.count = moments.count();
  stats.mean = Eigen::Map<const Vertices>(moments.mean().data(), n, 3);
  Eigen::VectorXd sd = moments.std_dev();
  for (Eigen::Index i = 0; i < sd.size(); ++i)
    if (sd[i] == 0.0) sd[i] = 1e-8;
  stats.std = Eigen::Map<const Vertices>(sd.data(), n, 3);
  return stats;
}

}  // namespace

VertexStatistics build_coordinate_cache(const Dataset& dataset, int n, const std::vector<char>& in_statistics,
                                        const std::filesystem::path& cache_file, int threads) {
  const long long subjects = static_cast<long long>(dataset.entries.size());
  RunningMoments moments(3 * static_cast<Eigen::Index>(n));
  ProgressBar progress("reading meshes", subjects);
  write_file_atomically(cache_file, [&](std::ostream& out) {
    const std::string header = make_npy_header("<f4", {subjects, n, 3});
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    const long long batch = 4 * std::max(1, threads);  // a few meshes in flight per thread
    std::vector<Mesh> meshes;
    std::vector<float> buffer(static_cast<size_t>(n) * 3);
    for (long long first = 0; first < subjects; first += batch) {
      const long long count = std::min(batch, subjects - first);
      meshes.assign(static_cast<size_t>(count), Mesh{});
      parallel_for(count, threads, [&](long long i) {
        const DatasetEntry& e = dataset.entries[static_cast<size_t>(first + i)];
        Mesh m = read_mesh(e.file);
        check_mesh_against_template(m, n, e.file.string());
        meshes[static_cast<size_t>(i)].V = std::move(m.V);
      });
      for (long long i = 0; i < count; ++i) {
        const Vertices& V = meshes[static_cast<size_t>(i)].V;
        for (int v = 0; v < n; ++v)
          for (int c = 0; c < 3; ++c) buffer[3 * static_cast<size_t>(v) + c] = static_cast<float>(V(v, c));
        out.write(reinterpret_cast<const char*>(buffer.data()), static_cast<std::streamsize>(buffer.size() * 4));
        if (in_statistics[static_cast<size_t>(first + i)])
          moments.add(Eigen::Map<const Eigen::VectorXd>(V.data(), 3 * static_cast<Eigen::Index>(n)));
        progress.advance();
      }
    }
  });
  progress.finish();
  return statistics_of(moments, n);
}

VertexStatistics align_coordinate_cache(const std::filesystem::path& cache_file, const std::vector<char>& in_statistics,
                                        int threads, int* iterations) {
  const CoordinateCache cache(cache_file);
  const long long subjects = cache.subject_count();
  const int n = cache.vertex_count();
  std::vector<long long> training;
  for (long long s = 0; s < subjects; ++s)
    if (in_statistics[static_cast<size_t>(s)]) training.push_back(s);
  if (training.empty()) throw InputError(cache_file.string() + ": no training subjects to align");
  // The mean of the aligned training subjects, each Kabsch-fitted to `reference`.
  auto aligned_mean = [&](const Vertices& reference) {
    std::vector<Vertices> sums(static_cast<size_t>(std::max(1, threads)), Vertices::Zero(n, 3));
    parallel_for(static_cast<long long>(training.size()), threads, [&](long long k) {
      const Vertices v = cache.subject(training[static_cast<size_t>(k)]);
      sums[static_cast<size_t>(k % std::max(1, threads))] += apply_alignment(procrustes(v, reference, false), v);
    });
    Vertices mean = Vertices::Zero(n, 3);
    for (const Vertices& s : sums) mean += s;  // fixed order: the same bytes for any timing
    return Vertices(mean / static_cast<double>(training.size()));
  };
  Vertices raw_mean = Vertices::Zero(n, 3);
  for (const long long s : training) raw_mean += cache.subject(s);
  raw_mean /= static_cast<double>(training.size());
  Vertices mean = raw_mean;
  const Eigen::RowVector3d centroid = raw_mean.colwise().mean();  // once, not per row inside the reduction
  const double size = std::sqrt((raw_mean.rowwise() - centroid).rowwise().squaredNorm().sum());
  int used = 0;
  for (; used < 20; ++used) {
    Vertices next = aligned_mean(mean);
    next = apply_alignment(procrustes(next, raw_mean, false), next);  // the gauge: the data's own frame
    const double moved = std::sqrt((next - mean).rowwise().squaredNorm().sum());
    mean = std::move(next);
    if (moved <= 1e-9 * size) break;
  }
  if (iterations) *iterations = used + 1;
  RunningMoments moments(3 * static_cast<Eigen::Index>(n));
  ProgressBar progress("aligning meshes (Procrustes)", subjects);
  write_file_atomically(cache_file, [&](std::ostream& out) {
    const std::string header = make_npy_header("<f4", {subjects, n, 3});
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    std::vector<float> buffer(static_cast<size_t>(n) * 3);
    for (long long s = 0; s < subjects; ++s) {
      const Vertices v = cache.subject(s);
      const Vertices aligned = apply_alignment(procrustes(v, mean, false), v);
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) buffer[3 * static_cast<size_t>(i) + c] = static_cast<float>(aligned(i, c));
      out.write(reinterpret_cast<const char*>(buffer.data()), static_cast<std::streamsize>(buffer.size() * 4));
      if (in_statistics[static_cast<size_t>(s)]) moments.add(Eigen::Map<const Eigen::VectorXd>(aligned.data(), 3 * static_cast<Eigen::Index>(n)));
      if (s % 32 == 31) cache.release(s - 31, s + 1);
      progress.advance();
    }
  });
  progress.finish();
  return statistics_of(moments, n);
}

CoordinateCache::CoordinateCache(const std::filesystem::path& file) {
  const int fd = ::open(file.c_str(), O_RDONLY);
  if (fd < 0) throw InputError(file.string() + ": cannot open the coordinate cache");
  struct stat st {};
  ::fstat(fd, &st);
  map_size_ = static_cast<std::size_t>(st.st_size);
  map_ = map_size_ ? ::mmap(nullptr, map_size_, PROT_READ, MAP_SHARED, fd, 0) : MAP_FAILED;
  ::close(fd);
  if (map_ == MAP_FAILED) {
    map_ = nullptr;
    throw InputError(file.string() + ": cannot memory-map the coordinate cache");
  }
  const std::string head(static_cast<const char*>(map_), std::min<std::size_t>(map_size_, 4096));
  const NpyHeader h = parse_npy_header(head, file.string());
  if (h.dtype != "<f4" || h.shape.size() != 3 || h.shape[2] != 3)
    throw InputError(file.string() + ": not a coordinate cache (expected float32 of shape (S, N, 3))");
  subjects_ = h.shape[0];
  vertices_ = static_cast<int>(h.shape[1]);
  if (h.data_offset + static_cast<std::size_t>(h.element_count()) * 4 > map_size_)
    throw InputError(file.string() + ": coordinate cache is truncated");
  data_ = reinterpret_cast<const float*>(static_cast<const char*>(map_) + h.data_offset);
}

CoordinateCache::~CoordinateCache() {
  if (map_) ::munmap(map_, map_size_);
}

Vertices CoordinateCache::subject(long long s) const {
  return Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>>(subject_data(s), vertices_, 3)
      .cast<double>();
}

void CoordinateCache::release(long long first, long long last) const {
  const long page = ::sysconf(_SC_PAGESIZE);
  auto begin = reinterpret_cast<std::uintptr_t>(subject_data(first));
  auto end = reinterpret_cast<std::uintptr_t>(subject_data(last));
  begin = (begin / page) * page;
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_DONTNEED);
}

}  // namespace ledvae
