// `ledvae demo` and `ledvae report`.
#include <cstdio>

#include "analysis/core/errors.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "studies/demo.h"
#include "studies/report.h"

namespace ledvae {

namespace fs = std::filesystem;

int demo_command(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  o.add_options()
      ("out", po::value<std::string>()->default_value("ledvae-demo"), "folder for everything the demo writes (replaced on each run)")
      ("subjects", po::value<int>()->default_value(400), "synthetic subjects of the training population")
      ("cohort", po::value<int>()->default_value(160), "subjects of the two-group cohort (half of them cases)")
      ("vertices", po::value<int>()->default_value(5000), "phantom vertex count")
      ("seed", po::value<std::uint64_t>()->default_value(1), "random seed")
      ("epochs", po::value<int>()->default_value(10), "LED-VAE training epochs")
      ("permutations", po::value<long>()->default_value(999), "label permutations of the group comparison");
  add_threads_option(o);
  po::variables_map vm;
  if (!parse_options("demo", "[--out ledvae-demo] [--subjects 400] [--cohort 160] [--epochs 10]",
                     "Runs the chain on the built-in phantom with no input: phantom -> synthetic training population ->\n"
                     "prepare -> a short LED-VAE training -> a two-group cohort with a known difference in the nose ->\n"
                     "encode -> eigenprojection study -> latent traversals -> group comparison with effect maps -> one\n"
                     "subject's profile -> report.html (figures need an X display: xvfb-run -a ledvae demo).",
                     o, args, vm))
    return 0;
  DemoOptions d;
  d.out = vm["out"].as<std::string>();
  d.subjects = vm["subjects"].as<int>();
  d.cohort = vm["cohort"].as<int>();
  d.vertices = vm["vertices"].as<int>();
  d.seed = vm["seed"].as<std::uint64_t>();
  d.epochs = vm["epochs"].as<int>();
  d.permutations = vm["permutations"].as<long>();
  d.threads = threads_option(vm);
  d.command_line = command_line;
  const DemoResult r = run_demo(d, Progress());
  std::printf("demo finished in %.1fs; model directory: %s; results: %s; report: %s\n", r.seconds, r.model.string().c_str(),
              r.results.string().c_str(), r.report.string().c_str());
  return 0;
}

int report_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  o.add_options()
      ("results", po::value<std::vector<std::string>>()->multitoken()->required(), "study results folders (ledvae study ... --out)")
      ("out", po::value<std::string>()->default_value("report.html"), "HTML file to write")
      ("title", po::value<std::string>()->default_value("ledvae report"), "page title")
      ("max-rows", po::value<int>()->default_value(60), "rows shown of each table");
  po::variables_map vm;
  if (!parse_options("report", "--results DIR... [--out report.html]",
                     "One self-contained HTML page (images embedded, no network) from study results folders: headline\n"
                     "numbers first, a section per folder with its figures and tables, and the provenance.", o, args, vm))
    return 0;
  std::vector<fs::path> folders;
  for (const auto& f : vm["results"].as<std::vector<std::string>>()) folders.emplace_back(f);
  if (vm["max-rows"].as<int>() < 1) throw UsageError("--max-rows must be at least 1");
  write_report(folders, vm["out"].as<std::string>(), vm["title"].as<std::string>(), static_cast<size_t>(vm["max-rows"].as<int>()));
  std::printf("report: %s (%zu results folders)\n", vm["out"].as<std::string>().c_str(), folders.size());
  return 0;
}

}  // namespace ledvae
