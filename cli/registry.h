// The one registry of the `ledvae` command line: top-level commands and the `study <kind>`
// subcommands, each a name, a one-line summary and a thin function (arguments -> exit code) that maps
// the options onto a workflow's or study's options struct, runs it and prints. One usage printer
// serves both levels. Exit codes: 0 success, 1 internal error, 2 usage error, 3 bad input data,
// 4 training diverged, 5 an allocation refused (analysis/core/memory.h), 128 + signal after SIGINT or SIGTERM
// (analysis/core/interruption.h).
#pragma once
#include <string>
#include <vector>

namespace ledvae {

enum ExitCode { kExitOk = 0, kExitInternal = 1, kExitUsage = 2, kExitInput = 3, kExitDiverged = 4, kExitOutOfMemory = 5, kExitPeerLost = 6 };

// args: what follows the command's name; command_line: the whole invocation (for provenance).
using CommandFunction = int (*)(const std::vector<std::string>& args, const std::string& command_line);

struct CommandEntry {
  std::string group;  // "" for top-level commands, "study" for the study kinds
  std::string name;
  std::string summary;
  CommandFunction run = nullptr;  // nullptr: the entry names a group
};

const std::vector<CommandEntry>& command_registry();
int run_cli(int argc, char** argv);

}  // namespace ledvae
