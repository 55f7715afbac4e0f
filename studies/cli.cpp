#include "studies/cli.h"

#include <iostream>

#include "analysis/errors.h"
#include "analysis/progress.h"
#include "studies/version.h"

namespace ledvae {

namespace {

void print_usage(std::ostream& out) {
  out << "usage: ledvae [--quiet] <command> [options]\n\n"
         "Shape analysis with the local-eigenprojection disentangled VAE (LED-VAE).\n\ncommands:\n";
  for (const auto& c : subcommands()) {
    out << "  " << c.name << std::string(c.name.size() < 10 ? 10 - c.name.size() : 1, ' ') << c.summary << "\n";
  }
  out << "\n`ledvae <command> --help` documents every option of a command and its default.\n"
         "global options: --help, --version, --quiet (no progress output)\n"
         "exit codes: 0 success, 1 internal error, 2 usage error, 3 bad input data\n";
}

}  // namespace

int run_cli(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  std::string command_line = "ledvae";
  for (const auto& a : args) command_line += " " + a;
  size_t first = 0;
  while (first < args.size() && args[first].rfind("-", 0) == 0) {
    const std::string& a = args[first];
    if (a == "--help" || a == "-h") { print_usage(std::cout); return kExitOk; }
    if (a == "--version") { std::cout << "ledvae " << kLedvaeVersion << "\n"; return kExitOk; }
    if (a == "--quiet" || a == "-q") { set_progress_enabled(false); ++first; continue; }
    std::cerr << "ledvae: unknown global option '" << a << "'\n";
    print_usage(std::cerr);
    return kExitUsage;
  }
  if (first >= args.size()) {
    print_usage(std::cerr);
    return kExitUsage;
  }
  const std::string name = args[first];
  for (const auto& c : subcommands()) {
    if (c.name != name) continue;
    const std::vector<std::string> rest(args.begin() + static_cast<long>(first) + 1, args.end());
    try {
      return c.run(rest, command_line);
    } catch (const UsageError& e) {
      std::cerr << "ledvae " << name << ": " << e.what() << "\n";
      return kExitUsage;
    } catch (const InputError& e) {
      std::cerr << "ledvae " << name << ": error: " << e.what() << "\n";
      return kExitInput;
    } catch (const DivergedError& e) {
      std::cerr << "ledvae " << name << ": diverged: " << e.what() << "\n";
      return kExitDiverged;
    } catch (const std::exception& e) {
      std::cerr << "ledvae " << name << ": internal error: " << e.what() << "\n";
      return kExitInternal;
    }
  }
  std::cerr << "ledvae: unknown command '" << name << "'\n";
  print_usage(std::cerr);
  return kExitUsage;
}

}  // namespace ledvae
