#include "studies/options.h"

#include <iostream>

#include "analysis/errors.h"

namespace ledvae {

bool parse_options(const std::string& command, const std::string& usage, const std::string& description,
                   po::options_description& options, const std::vector<std::string>& args, po::variables_map& vm) {
  options.add_options()("help,h", "show this help and exit");
  try {
    po::store(po::command_line_parser(args).options(options).run(), vm);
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
