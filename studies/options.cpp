#include "studies/options.h"

#include <iostream>

#include "analysis/errors.h"
#include "analysis/parallel.h"

namespace ledvae {

int threads_option(const po::variables_map& vm) {
  const int t = vm["threads"].as<int>();
  if (t < 0) throw UsageError("--threads must be 0 (all cores) or positive");
  return t > 0 ? t : hardware_threads();
}

bool parse_options(const std::string& command, const std::string& usage, const std::string& description,
                   po::options_description& options, const std::vector<std::string>& args, po::variables_map& vm,
                   const po::positional_options_description* positional) {
  options.add_options()("help,h", "show this help and exit");
  try {
    po::command_line_parser parser(args);
    parser.options(options);
    if (positional) parser.positional(*positional);
    po::store(parser.run(), vm);
    if (vm.count("help")) {
      std::cout << "usage: ledvae " << command << " " << usage << "\n\n" << description << "\n\n" << options << "\n";
      return false;
    }
    po::notify(vm);
  } catch (const po::error& e) {
    throw UsageError(std::string(e.what()) + " (see `ledvae " + command + " --help`)");
  }
  return true;
}

}  // namespace ledvae
