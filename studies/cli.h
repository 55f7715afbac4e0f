// The `ledvae` command line: one binary, one subcommand per workflow. Exit codes: 0 success,
// 1 internal error, 2 usage error, 3 bad input data.
#pragma once
#include <functional>
#include <string>
#include <vector>

namespace ledvae {

enum ExitCode { kExitOk = 0, kExitInternal = 1, kExitUsage = 2, kExitInput = 3, kExitDiverged = 4 };

struct Subcommand {
  std::string name;
  std::string summary;
  // Receives the arguments after the subcommand name and the full command line (for provenance).
  std::function<int(const std::vector<std::string>& args, const std::string& command_line)> run;
};

const std::vector<Subcommand>& subcommands();
int run_cli(int argc, char** argv);

}  // namespace ledvae
