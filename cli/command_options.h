// The option tables of the commands the Python module offers too (python/), and their mapping onto the
// library's options structs: one parse for both, so that a keyword in Python means, defaults and checks
// what the option does on the command line. The scan sources (--scans, --subjects, files) stay the commands'.
#pragma once
#include <optional>
#include <string>

#include "cli/options.h"
#include "studies/compare_study.h"
#include "encoder/trainer.h"
#include "studies/profile_study.h"
#include "workflows/encode.h"
#include "workflows/register.h"

namespace ledvae {

po::options_description train_option_table();
TrainOptions train_options(const po::variables_map& vm, const std::string& command_line);  // resolve_train_options applied
po::options_description register_option_table();
RegisterOptions register_options(const po::variables_map& vm);  // scans left empty
// --scan-mm-per-unit of --register in encode and the studies (profile, change): the raw scan's unit in mm (a camera's: 1), for a
// model whose unit is not the scan's; UsageError without --register.
void add_study_scan_unit_option(po::options_description& o);
void apply_study_scan_unit_option(const po::variables_map& vm, std::optional<RegisterOptions>& registration);
po::options_description encode_option_table();
EncodeOptions encode_options(const po::variables_map& vm);      // scans left empty
po::options_description compare_option_table();
CompareOptions compare_options(const po::variables_map& vm, const std::string& command_line);
po::options_description profile_option_table();
ProfileOptions profile_options(const po::variables_map& vm, const std::string& command_line);

}  // namespace ledvae
