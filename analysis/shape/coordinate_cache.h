// The coordinate cache: every mesh of a dataset parsed once into one float32 .npy of shape (S, N, 3)
// (C order, readable with numpy.load(mmap_mode='r')), memory-mapped by later passes; and the per-vertex
// training mean and unbiased std (Welford in double, std 0 -> 1e-8) computed in the same pass.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "analysis/shape/dataset.h"
#include "analysis/geometry/mesh.h"

namespace ledvae {

struct VertexStatistics {
  Vertices mean;  // N x 3
  Vertices std;   // N x 3
  long long count = 0;
};

// Vertex count and finite coordinates; InputError naming the file (and the first bad vertex).
void check_mesh_against_template(const Mesh& mesh, int template_vertices, const std::string& file);

// Reads every entry (in order), checks it, writes the cache atomically and returns the statistics over
// the entries with in_statistics[i] != 0. Memory stays bounded: meshes are parsed in small batches.
VertexStatistics build_coordinate_cache(const Dataset& dataset, int template_vertices,
                                        const std::vector<char>& in_statistics,
                                        const std::filesystem::path& cache_file, int threads);

// Generalised Procrustes analysis (rigid: Kabsch, no scale) of the subjects with in_statistics[i] != 0:
// each is aligned to the running mean, which is held in the frame of the unaligned training mean (its
// own Kabsch fit to it), until the mean moves by less than 1e-9 of its size or 20 iterations. Then
// every subject of the cache (all splits) is aligned to the final mean and the cache rewritten
// atomically. Returns the statistics of the aligned training subjects; `iterations` the count used.
VertexStatistics align_coordinate_cache(const std::filesystem::path& cache_file, const std::vector<char>& in_statistics,
                                        int threads, int* iterations = nullptr);

class CoordinateCache {
 public:
  explicit CoordinateCache(const std::filesystem::path& file);
  ~CoordinateCache();
  CoordinateCache(const CoordinateCache&) = delete;
  CoordinateCache& operator=(const CoordinateCache&) = delete;

  long long subject_count() const { return subjects_; }
  int vertex_count() const { return vertices_; }
  const float* subject_data(long long s) const { return data_ + static_cast<std::int64_t>(s) * vertices_ * 3; }
  Vertices subject(long long s) const;  // as double, N x 3
  // Tells the kernel that subjects [first, last) are no longer needed (keeps resident memory flat
  // during sequential passes over caches larger than RAM).
  void release(long long first, long long last) const;

 private:
  void* map_ = nullptr;
  std::size_t map_size_ = 0;
  const float* data_ = nullptr;
  long long subjects_ = 0;
  int vertices_ = 0;
};

}  // namespace ledvae
