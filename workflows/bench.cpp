// `ledvae bench`: measured figures for the heavy steps, as JSON and as text. Timings are medians of
// --repeats runs; prepare runs in a child process so that its peak RSS is its own.
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <numeric>
#include <sstream>
#include <cstdarg>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/geometry/hierarchy.h"
#include "analysis/geometry/laplacian.h"
#include "analysis/geometry/spirals.h"
#include "analysis/shape/model_directory.h"
#include "analysis/core/parallel.h"
#include "analysis/core/random.h"
#include "analysis/stats/region_gwas.h"
#include "analysis/stats/f_tests.h"
#include "encoder/benchmark.h"
#include "workflows/bench.h"
#include "workflows/populations.h"
#include "analysis/core/version.h"

extern char** environ;

namespace ledvae {

namespace fs = std::filesystem;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

struct ChildRun {
  double seconds = 0;
  long peak_rss_kib = 0;
  int exit_code = -1;
};

ChildRun run_self(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  static std::string self = fs::read_symlink("/proc/self/exe").string();
  argv.push_back(self.data());
  std::vector<std::string> copy = args;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  const auto start = std::chrono::steady_clock::now();
  pid_t pid;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  const int failed = posix_spawn(&pid, self.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (failed != 0) throw std::runtime_error("bench: cannot start " + self);
  int status = 0;
  struct rusage usage {};
  wait4(pid, &status, 0, &usage);
  ChildRun r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.peak_rss_kib = usage.ru_maxrss;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// Codes of `regions` x 5 latents and `variants` dosages (binomial, MAF in [0.05, 0.5]) for `subjects`,
// generated chunk by chunk so that memory stays small; timed: RegionGwas::test (the region tests and the
// omnibus, r^2, F and p) on every chunk.
nlohmann::json benchmark_association(long variants, int subjects, int regions, int repeats, int threads) {
  const int kappa = 5, chunk = 4096;
  std::vector<Eigen::MatrixXd> codes;
  std::vector<std::string> names;
  Rng rng(7);
  for (int r = 0; r < regions; ++r) {
    Eigen::MatrixXd Y(subjects, kappa);
    for (Eigen::Index i = 0; i < Y.size(); ++i) Y.data()[i] = rng.normal();
    codes.push_back(Y);
    names.push_back("region " + std::to_string(r));
  }
  const RegionGwas association(codes, names, Eigen::MatrixXd::Ones(subjects, 1));
  const long chunks = (variants + chunk - 1) / chunk;
  std::vector<Eigen::MatrixXf> dosage_chunks(static_cast<size_t>(chunks));
  parallel_for(chunks, threads, [&](long long c) {
    Rng g = Rng::stream(11, static_cast<std::uint64_t>(c));
    const long count = std::min<long>(chunk, variants - c * chunk);
    Eigen::MatrixXf G(subjects, count);
    for (long v = 0; v < count; ++v) {
      const double maf = 0.05 + 0.45 * g.uniform();
      for (int s = 0; s < subjects; ++s) G(s, v) = static_cast<float>((g.uniform() < maf) + (g.uniform() < maf));
    }
    dosage_chunks[static_cast<size_t>(c)] = G;
  });
  std::vector<double> runs;
  double checksum = 0;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    std::vector<double> sums(static_cast<size_t>(chunks), 0.0);
    parallel_for(chunks, threads, [&](long long c) {
      const BlockTests t = association.test(dosage_chunks[static_cast<size_t>(c)], MissingCalls::MeanImputation);
      for (Eigen::Index v = 0; v < t.p.cols(); ++v)
        for (int w = 0; w < regions; ++w) sums[static_cast<size_t>(c)] += t.p(w, v);
    });
    runs.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    checksum = std::accumulate(sums.begin(), sums.end(), 0.0);
  }
  const double tests = static_cast<double>(variants) * regions;
  std::printf("association: %d regions x %ld variants x %d subjects (%.0f tests, %d threads): median %.2f s over %d runs, "
              "%.0f variants/s (mean p %.3f)\n", regions, variants, subjects, tests, threads, median(runs), repeats,
              variants / median(runs), checksum / tests);
  return {{"variants", variants}, {"subjects", subjects}, {"regions", regions}, {"seconds_median", median(runs)}, {"runs", runs},
          {"variants_per_second", variants / median(runs)}, {"mean_p", checksum / tests}};
}

}  // namespace

namespace {

std::string printed(const char* format, ...) {
  char buffer[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof buffer, format, args);
  va_end(args);
  return buffer;
}

void bench_eigen_and_hierarchy(const BenchOptions& o, const Template& t, int threads, BenchResult& result) {
  nlohmann::json& j = result.figures;
  std::vector<double> eigen_times, hierarchy_times, spiral_times;
  for (int r = 0; r < o.repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    parallel_for(t.region_count(), threads, [&](long long i) {
      const auto& vertices = t.regions()[i].feature;
      const int k = clamp_eigen_count(o.eigen_k, static_cast<int>(vertices.size()), nullptr);
      laplacian_eigenbasis(kirchhoff_laplacian(vertices, t.adjacency), k);
    });
    eigen_times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  j["eigendecomposition_seconds"] = {{"median", median(eigen_times)}, {"runs", eigen_times}};
  std::vector<int> level_vertices;
  for (int r = 0; r < o.repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    const Hierarchy h = build_hierarchy(t.mesh, o.sampling);
    const auto middle = std::chrono::steady_clock::now();
    for (size_t l = 0; l < o.sampling.size(); ++l) compute_spirals(h.meshes[l], 9, 1);
    hierarchy_times.push_back(std::chrono::duration<double>(middle - start).count());
    spiral_times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - middle).count());
    level_vertices.clear();
    for (const Mesh& m : h.meshes) level_vertices.push_back(m.vertex_count());
  }
  j["hierarchy_seconds"] = {{"median", median(hierarchy_times)}, {"runs", hierarchy_times}, {"vertices", level_vertices}};
  j["spirals_seconds"] = {{"median", median(spiral_times)}, {"runs", spiral_times}};
  std::string levels;
  for (int v : level_vertices) levels += (levels.empty() ? "" : " -> ") + std::to_string(v);
  result.lines.push_back(printed("hierarchy %s: median %.3f s; spirals of every level: median %.3f s", levels.c_str(),
                                 median(hierarchy_times), median(spiral_times)));
  result.lines.push_back(printed("eigendecomposition of %d regions (K = %d, %d threads): median %.3f s over %d runs",
                                 t.region_count(), o.eigen_k, threads, median(eigen_times), o.repeats));
}

std::vector<std::string> prepare_arguments(const BenchOptions& o, const fs::path& work, int threads) {
  std::string sampling;
  for (int f : o.sampling) sampling += (sampling.empty() ? "" : ",") + std::to_string(f);
  std::vector<std::string> a = {"--quiet", "prepare", "--template", o.template_file.string(), "--subjects",
                                (work / "population" / "subjects.csv").string(), "--out", (work / "model").string(),
                                "--force", "--eigen-k", std::to_string(o.eigen_k), "--kappa", std::to_string(o.kappa),
                                "--threads", std::to_string(threads), "--sampling", sampling};
  if (!o.template_options.palette.empty()) { a.push_back("--palette"); a.push_back(o.template_options.palette.string()); }
  if (o.template_options.include_contours) a.push_back("--include-contours");
  return a;
}

// A data-parallel iteration's figures and the model of its scaling to more nodes, each rank keeping its share of
// the batch (weak scaling): an iteration of W ranks takes the measured one of these ranks plus the extra time of a
// ring all-reduce over W, 2 (W - 1) / W of the gradient's bytes each way, at the measured time per MB (this
// machine's loopback) and at 10 Gbit/s Ethernet (1.25 GB/s, 50 us a message), none of it hidden behind the backward.
void data_parallel_figures(const NetworkTimings& n, BenchResult& result) {
  const double iteration = median(n.iteration_seconds), allreduce = median(n.allreduce_seconds);
  const double megabytes = n.parameters * 4.0 / 1e6;
  const double measured_per_mb = allreduce / megabytes;
  nlohmann::json& j = result.figures["training_iterations"][n.arch];
  j["world_size"] = n.world_size;
  j["parameters"] = n.parameters;
  j["allreduce_seconds_median"] = allreduce;
  j["allreduce_seconds_runs"] = n.allreduce_seconds;
  j["allreduce_seconds_per_megabyte"] = measured_per_mb;
  j["samples_per_second"] = n.batch / iteration;
  result.lines.push_back(printed("  %d ranks: %.1f meshes/s for the world; all-reduce of the gradient (%lld values, %.2f MB): median %.4f s "
                                 "(%.2g s per MB)", n.world_size, n.batch / iteration, n.parameters, megabytes, allreduce, measured_per_mb));
  const auto ring = [&](int w, double per_mb, double latency) {
    return 2.0 * (w - 1) / w * megabytes * per_mb + 2.0 * (w - 1) * latency;
  };
  const double exposed_here = ring(n.world_size, measured_per_mb, 0);
  nlohmann::json model = nlohmann::json::array();
  for (int w : {8, 32, 128}) {
    const double per_rank = static_cast<double>(n.batch) / n.world_size;
    const double loopback = iteration + ring(w, measured_per_mb, 0) - exposed_here;
    const double ethernet = iteration + ring(w, 1.0 / 1250, 50e-6) - exposed_here;
    model.push_back({{"nodes", w}, {"iteration_seconds_measured_per_mb", loopback}, {"samples_per_second_measured_per_mb", w * per_rank / loopback},
                     {"iteration_seconds_10gbe", ethernet}, {"samples_per_second_10gbe", w * per_rank / ethernet}});
    result.lines.push_back(printed("  model, %d nodes x %.0f meshes: %.3f s an iteration, %.0f meshes/s at the measured all-reduce; "
                                   "%.3f s, %.0f meshes/s at 10 GbE", w, per_rank, loopback, w * per_rank / loopback, ethernet,
                                   w * per_rank / ethernet));
  }
  j["scaling_model"] = model;
}

// The iteration against its floor (matrix products at the measured sgemm rate), the BLAS, and the iterations' peak RSS.
void floor_and_memory_figures(const NetworkTimings& n, BenchResult& result) {
  nlohmann::json& j = result.figures["training_iterations"][n.arch];
  const double seconds = median(n.iteration_seconds);
  j["blas"] = n.blas;
  j["sgemm_gflops"] = n.sgemm_gflops;
  j["peak_rss_mib"] = n.peak_rss_kib / 1024.0;
  j["peak_rss_of"] = n.peak_rss_reset ? "the iterations" : "the whole process";
  std::string line = printed("  BLAS %s: sgemm %.1f GFLOP/s at %d threads", n.blas.c_str(), n.sgemm_gflops, n.threads);
  if (n.iteration_gflop > 0) {
    const double floor = n.iteration_gflop / n.sgemm_gflops;
    j["iteration_gflop"] = n.iteration_gflop;
    j["floor_seconds"] = floor;
    j["relative_to_floor"] = seconds / floor;
    line += printed("; the iteration's matrix products %.2f GFLOP: floor %.3f s, the iteration %.2f x it", n.iteration_gflop, floor, seconds / floor);
  }
  result.lines.push_back(line);
  result.lines.push_back(printed("  peak RSS %s: %.0f MiB", n.peak_rss_reset ? "over the iterations" : "of the process", n.peak_rss_kib / 1024.0));
}

// prepare in a child process (so that its peak RSS is its own) on synthetic subjects, and the network.
void bench_prepare_and_network(const BenchOptions& o, const Template& t, int threads, BenchResult& result) {
  fs::path work = o.work;
  const bool temporary = work.empty();
  if (temporary) work = fs::temp_directory_path() / ("ledvae-bench-" + std::to_string(::getpid()));
  fs::create_directories(work);
  SynthOptions s;
  s.subjects = o.subjects;
  const auto synth_start = std::chrono::steady_clock::now();
  write_synthetic_population(t, s, work / "population", true, threads);
  const double synth_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - synth_start).count();
  std::vector<double> times;
  long peak = 0;
  for (int r = 0; r < o.repeats; ++r) {
    const ChildRun run = run_self(prepare_arguments(o, work, threads));
    if (run.exit_code != 0) throw std::runtime_error("bench: prepare failed with exit code " + std::to_string(run.exit_code));
    times.push_back(run.seconds);
    peak = std::max(peak, run.peak_rss_kib);
  }
  const ModelDirectory model(work / "model");
  const auto cache_bytes = fs::file_size(model.coordinates_file());
  result.figures["prepare"] = {{"subjects", o.subjects}, {"synth_seconds", synth_seconds}, {"wall_seconds_median", median(times)},
                               {"wall_seconds_runs", times}, {"peak_rss_mib", peak / 1024.0},
                               {"coordinate_cache_mib", cache_bytes / 1048576.0}};
  result.lines.push_back(printed("prepare on %d synthetic subjects: median %.2f s over %d runs, peak RSS %.1f MiB "
                                 "(coordinate cache %.1f MiB); synth took %.1f s",
                                 o.subjects, median(times), o.repeats, peak / 1024.0, cache_bytes / 1048576.0, synth_seconds));
  if (o.network) {
    double first = 0, first_per_mesh = 0;
    result.figures["training_iterations"] = nlohmann::json::object();
    for (const std::string& arch : o.archs) {
      const NetworkTimings n = benchmark_network(model.root(), arch, o.batch_size, o.iterations, threads, o.world.distributed() ? 0 : 2048, o.world);
      const double seconds = median(n.iteration_seconds);
      const double per_mesh = seconds / n.training_meshes_per_iteration;  // an epoch's cost per training mesh
      if (first == 0) {
        first = seconds;
        first_per_mesh = per_mesh;
      }
      result.figures["training_iterations"][n.arch] = {{"median_seconds", seconds}, {"runs", n.iteration_seconds}, {"batch", n.batch},
                                                       {"threads", n.threads}, {"training_meshes_per_iteration", n.training_meshes_per_iteration},
                                                       {"relative_to_" + o.archs.front(), seconds / first},
                                                       {"epoch_relative_to_" + o.archs.front(), per_mesh / first_per_mesh}};
      const std::string ranks = n.world_size > 1 ? printed(" over %d ranks of %d each", n.world_size, n.batch / n.world_size) : "";
      std::string line = printed("training iteration (%s, batch %d%s, %d training meshes, %d threads): median %.3f s over %zu "
                                 "(%.2f x %s per iteration, %.2f x per epoch)", n.arch.c_str(), n.batch, ranks.c_str(),
                                 n.training_meshes_per_iteration, n.threads, seconds, n.iteration_seconds.size(), seconds / first,
                                 o.archs.front().c_str(), per_mesh / first_per_mesh);
      if (n.encode_meshes_per_second > 0) {
        result.figures["training_iterations"][n.arch]["encode_meshes_per_second"] = n.encode_meshes_per_second;
        line += printed("; encode %.0f meshes/s", n.encode_meshes_per_second);
      }
      result.lines.push_back(line);
      floor_and_memory_figures(n, result);
      if (n.world_size > 1) data_parallel_figures(n, result);
    }
  }
  if (temporary) fs::remove_all(work);
}

}  // namespace

BenchResult run_bench(const BenchOptions& o) {
  if (o.repeats < 1) throw UsageError("--repeats must be at least 1");
  if (o.template_file.empty() && o.associate_variants <= 0) throw UsageError("give --template, --associate N, or both");
  const int threads = resolve_threads(o.threads);
  BenchResult result;
  result.figures["program"] = std::string("ledvae ") + kLedvaeVersion;
  result.figures["threads"] = threads;
  result.figures["hardware_threads"] = hardware_threads();
  if (o.associate_variants > 0)
    result.figures["association"] = benchmark_association(o.associate_variants, o.associate_subjects, o.associate_regions, o.repeats, threads);
  if (o.template_file.empty()) return result;
  const Template t = load_template(o.template_file, o.template_options);
  result.figures["template"] = {{"file", o.template_file.string()}, {"vertices", t.vertex_count()}, {"regions", t.region_count()}};
  bench_eigen_and_hierarchy(o, t, threads, result);
  if (o.subjects > 0) bench_prepare_and_network(o, t, threads, result);
  return result;
}

}  // namespace ledvae
