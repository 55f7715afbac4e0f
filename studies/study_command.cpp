#include <iostream>

#include "analysis/errors.h"
#include "studies/studies.h"

namespace ledvae {

namespace {
struct Study {
  const char* name;
  const char* summary;
  int (*run)(const std::vector<std::string>&, const std::string&);
};
const Study kStudies[] = {
    {"eigenprojections", "distributions and normality of the local eigenprojections of a model's meshes", eigenprojection_study},
    {"normality", "the same normality tests on any numeric columns of a CSV", normality_study},
    {"compare", "per-region group comparison of codes (Hotelling / MANOVA / MANCOVA, permutations, effect maps)", compare_study},
    {"associate", "per-region canonical correlation of codes with genotype dosages", associate_study},
    {"profile", "one subject's normative profile against a reference cohort", profile_study},
    {"traversals", "per-latent traversals of the generator: displacement per region, in-region share", traversal_study},
};

void print_studies(std::ostream& out) {
  out << "usage: ledvae study <kind> [options]   (ledvae study <kind> --help for its options)\n\nkinds:\n";
  for (const Study& s : kStudies) out << "  " << s.name << std::string(18 - std::string(s.name).size(), ' ') << s.summary << "\n";
}
}  // namespace

int study_command(const std::vector<std::string>& args, const std::string& command_line) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    print_studies(std::cout);
    return args.empty() ? 2 : 0;
  }
  for (const Study& s : kStudies)
    if (args[0] == s.name) return s.run(std::vector<std::string>(args.begin() + 1, args.end()), command_line);
  print_studies(std::cerr);
  throw UsageError("unknown study '" + args[0] + "'");
}

}  // namespace ledvae
