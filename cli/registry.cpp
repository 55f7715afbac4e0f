#include "cli/registry.h"

#include "analysis/core/process_group.h"

#include <csignal>
#include <iostream>

#include "analysis/core/errors.h"
#include "analysis/core/interruption.h"
#include "analysis/core/memory.h"
#include "analysis/core/progress.h"
#include "analysis/core/version.h"
#include "encoder/train_world.h"
#include "cli/commands.h"
#include "studies/study_output.h"

namespace ledvae {

const std::vector<CommandEntry>& command_registry() {
  static const std::vector<CommandEntry> registry = {
      {"", "demo", "run the whole chain on the built-in phantom (no input needed)", demo_command},
      {"", "phantom", "write the built-in procedural head template", phantom_command},
      {"", "synth", "synthetic population with known per-region factors on a template", synth_command},
      {"", "sample", "sample a PCA shape model", sample_command},
      {"", "transfer-pca", "carry a PCA shape model of another topology into a template's", transfer_pca_command},
      {"", "prepare", "template + meshes -> model directory (local eigenbases, split, normalisation)", prepare_command},
      {"", "train", "train the generative model of a prepared model directory (led-ae by default; the LED-VAE or a plain VAE)", train_command},
      {"", "register", "raw scans (any topology, holes, any pose) -> meshes in the model's template correspondence", register_command},
      {"", "simulate-scan", "a mesh in correspondence made to look like a raw camera scan (tests and benchmarks)", simulate_scan_command},
      {"", "encode", "scans -> per-region codes CSV (exact local eigenprojections, or a trained encoder's mu)", encode_command},
      {"", "generate", "meshes from random codes, a codes CSV or a latent traversal", generate_command},
      {"", "evaluate", "the paper's metrics: reconstruction (mm), diversity, specificity, generation (MMD, COV, 1-NNA, JSD); MIG and DCI with factors", evaluate_command},
      {"", "render", "render a mesh with its region colours to PNG", render_command},
      {"", "edit", "interactive latent editor: a region's sliders move its part of the generated head", edit_command},
      {"", "info", "version, LibTorch threads, CUDA and BLAS speed", info_command},
      {"", "study", "statistical studies: eigenprojections, normality, signed-distance, locality, compare, associate, profile, normative, change, traversals, interpolate, swap, manipulate", nullptr},
      {"", "report", "one self-contained HTML page from study results folders", report_command},
      {"", "bench", "benchmark the eigendecomposition and prepare on a template", bench_command},
      {"study", study_kind_name(StudyKind::Eigenprojections), "distributions and normality of the local eigenprojections of a model's meshes", eigenprojection_study_command},
      {"study", study_kind_name(StudyKind::Normality), "the same normality tests on any numeric columns of a CSV", normality_study_command},
      {"study", study_kind_name(StudyKind::Locality), "does a change in one region move only that region's codes: the regions x regions change matrix", locality_study_command},
      {"study", study_kind_name(StudyKind::SignedDistance), "which displacement field makes the better eigenprojection targets: normality, read-out, retest", signed_distance_study_command},
      {"study", study_kind_name(StudyKind::Compare), "per-region group comparison of codes (Hotelling / MANOVA / MANCOVA, permutations, effect maps)", compare_study_command},
      {"study", study_kind_name(StudyKind::Associate), "per-region canonical correlation of codes with genotype dosages", associate_study_command},
      {"study", study_kind_name(StudyKind::Profile), "one subject's normative profile against a reference cohort", profile_study_command},
      {"study", study_kind_name(StudyKind::Normative), "a normative model of the codes over age (splines) and covariates, for profiles", normative_study_command},
      {"study", study_kind_name(StudyKind::Change), "one subject's change between two scans, region by region, against measured test-retest noise", change_study_command},
      {"study", study_kind_name(StudyKind::Traversals), "per-latent traversals of the generator: displacement per region, in-region share", traversal_study_command},
      {"study", study_kind_name(StudyKind::Interpolate), "interpolation and progressive per-region replacement between two subjects", interpolate_study_command},
      {"study", study_kind_name(StudyKind::Swap), "latent swapping: each region's codes of one subject put into another", swap_study_command},
      {"study", study_kind_name(StudyKind::Manipulate), "direct manipulation: move chosen vertices to targets through their region's codes only", manipulate_study_command},
  };
  return registry;
}

namespace {

void print_usage(std::ostream& out, const std::string& group) {
  if (group.empty())
    out << "usage: ledvae [--quiet] <command> [options]\n\n"
           "Shape analysis with the local-eigenprojection disentangled VAE (LED-VAE).\n\ncommands:\n";
  else
    out << "usage: ledvae " << group << " <kind> [options]   (ledvae " << group << " <kind> --help for its options)\n\nkinds:\n";
  const size_t width = group.empty() ? 10 : 18;
  for (const CommandEntry& c : command_registry()) {
    if (c.group != group) continue;
    out << "  " << c.name << std::string(c.name.size() < width ? width - c.name.size() : 1, ' ') << c.summary << "\n";
  }
  if (group.empty())
    out << "\n`ledvae <command> --help` documents every option of a command and its default.\n"
           "global options: --help, --version, --quiet (no progress output)\n"
           "exit codes: 0 success, 1 internal error, 2 usage error, 3 bad input data, 4 training diverged, 5 out of memory,\n"
           "6 another rank of a distributed run stopped, "
           "128 + signal when stopped by SIGINT (130) or SIGTERM (143): what was being written is left out, train keeps a checkpoint\n";
}

const CommandEntry* find_command(const std::string& group, const std::string& name) {
  for (const CommandEntry& c : command_registry())
    if (c.group == group && c.name == name) return &c;
  return nullptr;
}

int report_error(int code) {
  ProcessGroup::abort_if_distributed(code);  // the other ranks of an mpirun job would wait for this one forever
  return code;
}

int run_guarded(const std::string& name, CommandFunction run, const std::vector<std::string>& args, const std::string& command_line) {
  try {
    return run(args, command_line);
  } catch (const UsageError& e) {
    std::cerr << "ledvae " << name << ": " << e.what() << "\n";
    return report_error(kExitUsage);
  } catch (const InputError& e) {
    std::cerr << "ledvae " << name << ": error: " << e.what() << "\n";
    return report_error(kExitInput);
  } catch (const DivergedError& e) {
    std::cerr << "ledvae " << name << ": diverged: " << e.what() << "\n";
    return report_error(kExitDiverged);
  } catch (const PeerLostError& e) {
    std::cerr << "ledvae " << name << ": " << e.what() << "\n";
    return report_error(kExitPeerLost);
  } catch (const Interrupted& e) {
    // The shell's convention for a process ended by a signal; what it wrote is complete or absent.
    std::cerr << "ledvae " << name << ": " << e.what() << "\n";
    if (ProcessGroup::in_distributed_job() && e.signal() == SIGTERM)
      std::cerr << "ledvae " << name << ": (mpirun stops every rank with SIGTERM when one of them fails; its message says which)\n";
    return report_error(128 + e.signal());
  } catch (const std::exception& e) {
    std::uint64_t requested = 0;
    if (is_allocation_failure(e.what(), &requested)) {  // std::bad_alloc, or LibTorch's allocator with its stack trace
      std::cerr << "ledvae " << name << ": " << out_of_memory_message(requested) << "\n";
      return report_error(kExitOutOfMemory);
    }
    std::cerr << "ledvae " << name << ": internal error: " << e.what() << "\n";
    return report_error(kExitInternal);
  }
}

}  // namespace

int run_cli(int argc, char** argv) {
  // Past the file-size limit (ulimit -f, a scheduler's quota) a write then fails with EFBIG, which the
  // writers report as exit 3 naming the file and leaving nothing half-written; by default the kernel's
  // SIGXFSZ would kill the process mid-write instead.
  std::signal(SIGXFSZ, SIG_IGN);
  install_interrupt_handlers();
  std::vector<std::string> args(argv + 1, argv + argc);
  std::string command_line = "ledvae";
  for (const auto& a : args) command_line += " " + a;
  size_t first = 0;
  while (first < args.size() && args[first].rfind("-", 0) == 0) {
    const std::string& a = args[first];
    if (a == "--help" || a == "-h") { print_usage(std::cout, ""); return kExitOk; }
    if (a == "--version") { std::cout << "ledvae " << kLedvaeVersion << "\n"; return kExitOk; }
    if (a == "--quiet" || a == "-q") { set_progress_enabled(false); ++first; continue; }
    std::cerr << "ledvae: unknown global option '" << a << "'\n";
    print_usage(std::cerr, "");
    return kExitUsage;
  }
  if (first >= args.size()) {
    print_usage(std::cerr, "");
    return kExitUsage;
  }
  const CommandEntry* command = find_command("", args[first]);
  if (!command) {
    std::cerr << "ledvae: unknown command '" << args[first] << "'\n";
    print_usage(std::cerr, "");
    return kExitUsage;
  }
  std::vector<std::string> rest(args.begin() + static_cast<long>(first) + 1, args.end());
  if (command->run) return run_guarded(command->name, command->run, rest, command_line);
  const std::string& group = command->name;  // a group: the next word names the kind
  if (rest.empty() || rest[0] == "--help" || rest[0] == "-h") {
    print_usage(rest.empty() ? std::cerr : std::cout, group);
    return rest.empty() ? kExitUsage : kExitOk;
  }
  const CommandEntry* kind = find_command(group, rest[0]);
  if (!kind) {
    print_usage(std::cerr, group);
    std::cerr << "ledvae " << group << ": unknown " << group << " '" << rest[0] << "'\n";
    return kExitUsage;
  }
  return run_guarded(group + " " + kind->name, kind->run, std::vector<std::string>(rest.begin() + 1, rest.end()), command_line);
}

}  // namespace ledvae
