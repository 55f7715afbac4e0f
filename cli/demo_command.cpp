// `ledvae demo` and `ledvae report`.
#include <cstdio>

#include "analysis/core/errors.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "studies/demo.h"
#include "studies/patient_report.h"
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
      ("results", po::value<std::vector<std::string>>()->multitoken(), "study results folders (ledvae study ... --out): the analyst's report")
      ("patient", po::value<std::string>(), "instead of --results: a `study profile` results folder, for the patient report: one page a "
       "clinician reads without a table (the face with its deviation from the norm in a 3D view that turns, each region's percentile as "
       "a chart, what the registration can vouch for, the method and its limits in plain words)")
      ("change", po::value<std::string>(), "with --patient: a `study change` results folder of the same patient (the change since the "
       "earlier scan, also shown in the 3D view)")
      ("pdf", po::value<std::string>(), "with --patient: also print the page to this PDF (headless Chromium, A4)")
      ("chromium", po::value<std::string>()->default_value("chromium"), "the Chromium program for --pdf")
      ("out", po::value<std::string>(), "HTML file to write (default report.html; with --patient, patient_report.html)")
      ("title", po::value<std::string>(), "page title (default: ledvae report; with --patient, Head shape report: <subject>)")
      ("max-rows", po::value<int>()->default_value(60), "rows shown of each table (--results)");
  po::variables_map vm;
  if (!parse_options("report", "--results DIR... [--out report.html] | --patient PROFILE_DIR [--change CHANGE_DIR] [--pdf FILE]",
                     "One self-contained HTML page (images and scripts embedded, no network). With --results, the analyst's\n"
                     "report: headline numbers first, a section per folder with its figures and tables, and the provenance.\n"
                     "With --patient, the clinician's page of one profiled patient (three.js inlined for its 3D view).", o, args, vm))
    return 0;
  if (vm.count("results") == vm.count("patient")) throw UsageError("give --results DIR... (the analyst's report) or --patient DIR (one of the two)");
  if (vm.count("patient")) {
    PatientReportOptions p;
    p.profile = vm["patient"].as<std::string>();
    if (vm.count("change")) p.change = vm["change"].as<std::string>();
    if (vm.count("pdf")) p.pdf = vm["pdf"].as<std::string>();
    p.chromium = vm["chromium"].as<std::string>();
    p.out = vm.count("out") ? vm["out"].as<std::string>() : "patient_report.html";
    if (vm.count("title")) p.title = vm["title"].as<std::string>();
    write_patient_report(p);
    std::printf("patient report: %s%s\n", p.out.string().c_str(), p.pdf.empty() ? "" : (" and " + p.pdf.string()).c_str());
    return 0;
  }
  for (const char* patient_only : {"change", "pdf"})
    if (vm.count(patient_only)) throw UsageError(std::string("--") + patient_only + " is for the patient report (--patient)");
  std::vector<fs::path> folders;
  for (const auto& f : vm["results"].as<std::vector<std::string>>()) folders.emplace_back(f);
  if (vm["max-rows"].as<int>() < 1) throw UsageError("--max-rows must be at least 1");
  const std::string out = vm.count("out") ? vm["out"].as<std::string>() : "report.html";
  write_report(folders, out, vm.count("title") ? vm["title"].as<std::string>() : "ledvae report", static_cast<size_t>(vm["max-rows"].as<int>()));
  std::printf("report: %s (%zu results folders)\n", out.c_str(), folders.size());
  return 0;
}

}  // namespace ledvae
