// Boost.Program_options glue shared by the subcommands: parse with --help handling, turn every
// option error into a UsageError (exit 2) that names the option.
#pragma once
#include <boost/program_options.hpp>
#include <string>
#include <vector>

namespace ledvae {

namespace po = boost::program_options;

// Returns false when --help was given (after printing usage + options); throws UsageError otherwise.
// positional (optional) maps plain arguments to options, e.g. scan files.
bool parse_options(const std::string& command, const std::string& usage, const std::string& description,
                   po::options_description& options, const std::vector<std::string>& args, po::variables_map& vm,
                   const po::positional_options_description* positional = nullptr);

// The --threads option: 0 means every core; negative is a UsageError.
int threads_option(const po::variables_map& vm);

}  // namespace ledvae
