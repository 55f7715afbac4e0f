#include <cstdio>

#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/shape/model_directory.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "workflows/bench.h"

namespace ledvae {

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
      ("json", po::value<std::string>()->default_value(""), "also write the figures to this JSON file");
  add_threads_option(o);
  o.add_options()
      ("network", po::bool_switch(), "also time one training iteration and encoding on the prepared model")
      ("batch-size", po::value<int>()->default_value(16), "batch of the training-iteration benchmark")
      ("archs", po::value<std::string>()->default_value("led-vae"), "with --network: the architectures to time, comma-separated, "
       "or all (led-vae, vae, led-ae, dip-vae-i, sd-vae, lsgan, wgan, led-lsgan, led-wgan); each is reported against the first")
      ("iterations", po::value<int>()->default_value(10), "measured training iterations (after 2 warm-up ones)")
      ("world-size", po::value<int>()->default_value(1), "with --network: time the data-parallel iteration of this many ranks "
       "(start one bench per rank, as `train --world-size`), each on --batch-size / world-size meshes, the all-reduce of the "
       "gradient alone, and a model of the scaling to 8, 32 and 128 nodes")
      ("rank", po::value<int>()->default_value(0), "this bench's rank (0 to --world-size - 1)")
      ("master", po::value<std::string>()->default_value("127.0.0.1:29500"), "HOST:PORT where rank 0 listens")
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
  BenchOptions b;
  if (vm.count("template")) b.template_file = vm["template"].as<std::string>();
  b.template_options.palette = vm["palette"].as<std::string>();
  b.template_options.include_contours = vm["include-contours"].as<bool>();
  b.eigen_k = vm["eigen-k"].as<int>();
  b.kappa = vm["kappa"].as<int>();
  b.subjects = vm["subjects"].as<int>();
  b.repeats = vm["repeats"].as<int>();
  b.work = vm["work"].as<std::string>();
  b.threads = threads_option(vm);
  b.network = vm["network"].as<bool>();
  b.batch_size = vm["batch-size"].as<int>();
  b.iterations = vm["iterations"].as<int>();
  b.world.size = vm["world-size"].as<int>();
  b.world.rank = vm["rank"].as<int>();
  if (b.world.size < 1 || b.world.rank < 0 || b.world.rank >= b.world.size)
    throw UsageError("--world-size and --rank: expected a size of at least 1 and a rank below it");
  parse_master_address(vm["master"].as<std::string>(), "--master", b.world);
  const std::string archs = vm["archs"].as<std::string>();
  b.archs = archs == "all" ? std::vector<std::string>{"led-vae", "vae", "led-ae", "dip-vae-i", "sd-vae", "lsgan", "wgan", "led-lsgan", "led-wgan"}
                           : parse_name_list(archs);
  b.sampling = parse_int_list(vm["sampling"].as<std::string>(), "--sampling", 1);
  b.associate_variants = vm["associate"].as<long>();
  b.associate_subjects = vm["associate-subjects"].as<int>();
  b.associate_regions = vm["associate-regions"].as<int>();
  const BenchResult r = run_bench(b);
  for (const std::string& line : r.lines) std::printf("%s\n", line.c_str());
  const std::string json = vm["json"].as<std::string>();
  if (!json.empty()) write_file_atomically(json, [&](std::ostream& f) { f << write_json_text(r.figures); });
  return 0;
}

}  // namespace ledvae
