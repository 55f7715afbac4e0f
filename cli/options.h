// Boost.Program_options glue shared by every command: parsing with --help, the common options
// (--threads, --device, --force, --out), and parsers of lists, ranges and pairs. Every malformed value
// is a UsageError (exit 2) that names the option and what was expected.
#pragma once
#include <boost/program_options.hpp>
#include <initializer_list>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "encoder/runtime.h"

namespace ledvae {

namespace po = boost::program_options;

// Returns false when --help was given (after printing usage + options); throws UsageError otherwise.
// positional (optional) maps plain arguments to options, e.g. scan files.
bool parse_options(const std::string& command, const std::string& usage, const std::string& description,
                   po::options_description& options, const std::vector<std::string>& args, po::variables_map& vm,
                   const po::positional_options_description* positional = nullptr);

// --threads N (0: every core), --device cpu|cuda, --force, --out.
void add_threads_option(po::options_description& o, const char* what = "worker threads (0: all cores)");
int threads_option(const po::variables_map& vm);  // resolved: 0 becomes the core count
void add_device_option(po::options_description& o);
Device device_option(const po::variables_map& vm);  // UsageError for anything but cpu or cuda
// --threads and --device onto an options struct that has both.
template <class Options>
void set_runtime_options(const po::variables_map& vm, Options& options) {
  options.threads = threads_option(vm);
  options.device = device_option(vm);
}
void add_force_option(po::options_description& o, const char* what = "replace --out if it exists");
void add_out_option(po::options_description& o, const char* default_value, const char* what = "results folder");
// --mm-per-unit X: the given value (positive and finite, else UsageError), or nothing when not given.
void add_mm_per_unit_option(po::options_description& o);
std::optional<double> mm_per_unit_option(const po::variables_map& vm);

// "4,4,4,4" -> {4, 4, 4, 4}; every item an integer >= minimum; empty text -> {} when allow_empty.
std::vector<int> parse_int_list(const std::string& text, const std::string& option, int minimum, bool allow_empty = false);
// "0.5,2,1e-3" -> numbers (finite, whole items); UsageError naming the option and the item otherwise.
std::vector<double> parse_double_list(const std::string& text, const std::string& option);
// "a,b,c" -> names (empty items dropped).
std::vector<std::string> parse_name_list(const std::string& text);
// The value of --option when it is one of `choices`; UsageError listing them in order otherwise.
std::string choice_option(const po::variables_map& vm, const char* option, std::initializer_list<const char*> choices);
// "lo:hi" -> (lo, hi) with lo < hi.
std::pair<double, double> parse_range(const std::string& text, const std::string& option);
// "EVERY:FACTOR" -> (every >= 1, factor > 0).
std::pair<int, double> parse_every_factor(const std::string& text, const std::string& option);
// A whole-string integer; UsageError naming the option otherwise.
int parse_int(const std::string& text, const std::string& option);

}  // namespace ledvae
