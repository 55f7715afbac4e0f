#include "analysis/shape/coordinate_cache.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>

#include "analysis/core/errors.h"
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
  VertexStatistics stats;
  stats.count = moments.count();
  stats.mean = Eigen::Map<const Vertices>(moments.mean().data(), n, 3);
  Eigen::VectorXd sd = moments.std_dev();
  for (Eigen::Index i = 0; i < sd.size(); ++i)
    if (sd[i] == 0.0) sd[i] = 1e-8;
  stats.std = Eigen::Map<const Vertices>(sd.data(), n, 3);
  return stats;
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
