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

#include "analysis/errors.h"
#include "analysis/files.h"
#include "analysis/hierarchy.h"
#include "analysis/laplacian.h"
#include "analysis/spirals.h"
#include "analysis/model_directory.h"
#include "analysis/parallel.h"
#include "analysis/random.h"
#include "analysis/stats/association.h"
#include "analysis/stats/f_tests.h"
#include "encoder/benchmark.h"
#include "studies/bench.h"
#include "studies/options.h"
#include "studies/populations.h"
#include "studies/version.h"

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
// generated chunk by chunk so that memory stays small; timed: the r^2 products and the F p-values.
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
  const RegionAssociation association(codes, names, Eigen::MatrixXd::Ones(subjects, 1));
  const long chunks = (variants + chunk - 1) / chunk;
  std::vector<Eigen::MatrixXd> dosage_chunks(static_cast<size_t>(chunks));
  parallel_for(chunks, threads, [&](long long c) {
    Rng g = Rng::stream(11, static_cast<std::uint64_t>(c));
    const long count = std::min<long>(chunk, variants - c * chunk);
    Eigen::MatrixXd G(subjects, count);
    for (long v = 0; v < count; ++v) {
      const double maf = 0.05 + 0.45 * g.uniform();
      for (int s = 0; s < subjects; ++s) G(s, v) = (g.uniform() < maf) + (g.uniform() < maf);
    }
    dosage_chunks[static_cast<size_t>(c)] = G;
  });
  std::vector<double> runs;
  double checksum = 0;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    std::vector<double> sums(static_cast<size_t>(chunks), 0.0);
    parallel_for(chunks, threads, [&](long long c) {
      const Eigen::MatrixXd r2 = association.r2(dosage_chunks[static_cast<size_t>(c)]);
      for (Eigen::Index i = 0; i < r2.size(); ++i) sums[static_cast<size_t>(c)] += rao_f(1 - r2.data()[i], kappa, 1, subjects - 2).p_value;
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

int bench_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  o.add_options()
      ("template", po::value<std::string>(), "segmented template to benchmark on")
      ("palette", po::value<std::string>()->default_value(""), "region names CSV")
      ("include-contours", po::bool_switch(), "add contour vertices to the regions")
      ("eigen-k", po::value<int>()->default_value(50), "K eigenvectors per region")
      ("kappa", po::value<int>()->default_value(5), "selected components per region")
      ("subjects", po::value<int>()->default_value(200), "synthetic subjects for the prepare benchmark (0: skip it)")
      ("repeats", po::value<int>()->default_value(3), "runs per timing (the median is reported)")
      ("work", po::value<std::string>()->default_value(""), "scratch folder (default: a temporary folder, removed)")
      ("json", po::value<std::string>()->default_value(""), "also write the figures to this JSON file")
      ("threads", po::value<int>()->default_value(0), "worker threads (0: all cores)")
      ("network", po::bool_switch(), "also time one training iteration and encoding on the prepared model")
      ("batch-size", po::value<int>()->default_value(16), "batch of the training-iteration benchmark")
      ("iterations", po::value<int>()->default_value(10), "measured training iterations (after 2 warm-up ones)")
      ("sampling", po::value<std::string>()->default_value("4,4,4,4"), "hierarchy of the prepared model")
      ("associate", po::value<long>()->default_value(0), "time `study associate`'s computation on this many synthetic variants (0: skip)")
      ("associate-subjects", po::value<int>()->default_value(2000), "subjects of the association benchmark")
      ("associate-regions", po::value<int>()->default_value(12), "regions (5 latents each) of the association benchmark");
  po::variables_map vm;
  if (!parse_options("bench", "--template T.ply [--subjects 200] [--repeats 3] [--json out.json] | --associate 100000",
                     "Measures the eigendecomposition of every region (median of --repeats), then synthesises\n"
                     "--subjects meshes and times `ledvae prepare` on them in a child process (wall time, peak RSS).\n"
                     "--associate N times the region x variant association tests on synthetic codes and dosages.",
                     o, args, vm))
    return 0;
  const int repeats = vm["repeats"].as<int>();
  const int subjects = vm["subjects"].as<int>();
  if (repeats < 1) throw UsageError("--repeats must be at least 1");
  int threads = vm["threads"].as<int>();
  if (threads <= 0) threads = hardware_threads();
  nlohmann::json j;
  j["program"] = std::string("ledvae ") + kLedvaeVersion;
  j["threads"] = threads;
  j["hardware_threads"] = hardware_threads();
  if (!vm.count("template") && vm["associate"].as<long>() <= 0) throw UsageError("give --template, --associate N, or both");
  if (vm["associate"].as<long>() > 0) j["association"] = benchmark_association(vm["associate"].as<long>(), vm["associate-subjects"].as<int>(),
                                                                               vm["associate-regions"].as<int>(), repeats, threads);
  if (!vm.count("template")) {
    if (!vm["json"].as<std::string>().empty())
      write_file_atomically(vm["json"].as<std::string>(), [&](std::ostream& f) { f << write_json_text(j); });
    return 0;
  }
  TemplateOptions to;
  to.palette = vm["palette"].as<std::string>();
  to.include_contours = vm["include-contours"].as<bool>();
  const Template t = load_template(vm["template"].as<std::string>(), to);
  j["template"] = {{"file", vm["template"].as<std::string>()}, {"vertices", t.vertex_count()}, {"regions", t.region_count()}};

  std::vector<double> eigen_times;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    parallel_for(t.region_count(), threads, [&](long long i) {
      const auto& vertices = t.regions()[i].feature;
      const int k = clamp_eigen_count(vm["eigen-k"].as<int>(), static_cast<int>(vertices.size()), nullptr);
      laplacian_eigenbasis(kirchhoff_laplacian(vertices, t.adjacency), k);
    });
    eigen_times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  j["eigendecomposition_seconds"] = {{"median", median(eigen_times)}, {"runs", eigen_times}};
  std::vector<int> sampling;
  {
    std::stringstream in(vm["sampling"].as<std::string>());
    for (std::string item; std::getline(in, item, ',');) sampling.push_back(std::stoi(item));
  }
  std::vector<double> hierarchy_times, spiral_times;
  std::vector<int> level_vertices;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    const Hierarchy h = build_hierarchy(t.mesh, sampling);
    const auto middle = std::chrono::steady_clock::now();
    for (size_t l = 0; l < sampling.size(); ++l) compute_spirals(h.meshes[l], 9, 1);
    hierarchy_times.push_back(std::chrono::duration<double>(middle - start).count());
    spiral_times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - middle).count());
    level_vertices.clear();
    for (const Mesh& m : h.meshes) level_vertices.push_back(m.vertex_count());
  }
  j["hierarchy_seconds"] = {{"median", median(hierarchy_times)}, {"runs", hierarchy_times}, {"vertices", level_vertices}};
  j["spirals_seconds"] = {{"median", median(spiral_times)}, {"runs", spiral_times}};
  std::string levels;
  for (int v : level_vertices) levels += (levels.empty() ? "" : " -> ") + std::to_string(v);
  std::printf("hierarchy %s: median %.3f s; spirals of every level: median %.3f s\n", levels.c_str(),
              median(hierarchy_times), median(spiral_times));
  std::printf("eigendecomposition of %d regions (K = %d, %d threads): median %.3f s over %d runs\n", t.region_count(),
              vm["eigen-k"].as<int>(), threads, median(eigen_times), repeats);

  if (subjects > 0) {
    fs::path work = vm["work"].as<std::string>();
    const bool temporary = work.empty();
    if (temporary) work = fs::temp_directory_path() / ("ledvae-bench-" + std::to_string(::getpid()));
    fs::create_directories(work);
    SynthOptions s;
    s.subjects = subjects;
    const auto synth_start = std::chrono::steady_clock::now();
    write_synthetic_population(t, s, work / "population", true, threads);
    const double synth_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - synth_start).count();
    std::vector<double> times;
    long peak = 0;
    for (int r = 0; r < repeats; ++r) {
      std::vector<std::string> a = {"--quiet", "prepare", "--template", vm["template"].as<std::string>(),
                                    "--subjects", (work / "population" / "subjects.csv").string(), "--out",
                                    (work / "model").string(), "--force", "--eigen-k",
                                    std::to_string(vm["eigen-k"].as<int>()), "--kappa",
                                    std::to_string(vm["kappa"].as<int>()), "--threads", std::to_string(threads)};
      if (!to.palette.empty()) { a.push_back("--palette"); a.push_back(to.palette.string()); }
      if (to.include_contours) a.push_back("--include-contours");
      a.push_back("--sampling");
      a.push_back(vm["sampling"].as<std::string>());
      const ChildRun run = run_self(a);
      if (run.exit_code != 0) throw std::runtime_error("bench: prepare failed with exit code " + std::to_string(run.exit_code));
      times.push_back(run.seconds);
      peak = std::max(peak, run.peak_rss_kib);
    }
    const auto cache_bytes = fs::file_size(work / "model" / "coordinates.npy");
    j["prepare"] = {{"subjects", subjects}, {"synth_seconds", synth_seconds}, {"wall_seconds_median", median(times)},
                    {"wall_seconds_runs", times}, {"peak_rss_mib", peak / 1024.0},
                    {"coordinate_cache_mib", cache_bytes / 1048576.0}};
    std::printf("prepare on %d synthetic subjects: median %.2f s over %d runs, peak RSS %.1f MiB "
                "(coordinate cache %.1f MiB); synth took %.1f s\n",
                subjects, median(times), repeats, peak / 1024.0, cache_bytes / 1048576.0, synth_seconds);
    if (vm["network"].as<bool>()) {
      const NetworkTimings n = benchmark_network(work / "model", vm["batch-size"].as<int>(), vm["iterations"].as<int>(),
                                                 threads, 2048);
      j["training_iteration_seconds"] = {{"median", median(n.iteration_seconds)}, {"runs", n.iteration_seconds},
                                         {"batch", n.batch}, {"threads", n.threads}};
      j["encode_meshes_per_second"] = n.encode_meshes_per_second;
      std::printf("training iteration (LED-VAE, batch %d, %d threads): median %.3f s over %zu; encode %.0f meshes/s\n",
                  n.batch, n.threads, median(n.iteration_seconds), n.iteration_seconds.size(), n.encode_meshes_per_second);
    }
    if (temporary) fs::remove_all(work);
  }
  if (!vm["json"].as<std::string>().empty())
    write_file_atomically(vm["json"].as<std::string>(), [&](std::ostream& f) { f << write_json_text(j); });
  return 0;
}

}  // namespace ledvae
