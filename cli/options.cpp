#include "cli/options.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>

#include "analysis/core/enum_names.h"
#include "analysis/core/errors.h"
#include "analysis/core/parallel.h"

namespace ledvae {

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

void add_threads_option(po::options_description& o, const char* what) {
  o.add_options()("threads", po::value<int>()->default_value(0), what);
}

int threads_option(const po::variables_map& vm) {
  return resolve_threads(vm["threads"].as<int>());
}

void add_device_option(po::options_description& o) {
  o.add_options()("device", po::value<std::string>()->default_value("cpu"),
                  "cpu or cuda (a GPU: needs a LibTorch built with CUDA, see the README; Debian's is CPU-only and refuses it)");
}

Device device_option(const po::variables_map& vm) { return parse_device(vm["device"].as<std::string>()); }

void add_force_option(po::options_description& o, const char* what) { o.add_options()("force", po::bool_switch(), what); }

void add_out_option(po::options_description& o, const char* default_value, const char* what) {
  o.add_options()("out", po::value<std::string>()->default_value(default_value), what);
}

void add_mm_per_unit_option(po::options_description& o) {
  o.add_options()("mm-per-unit", po::value<double>(),
                  "millimetres per model unit (default: the model's, prepare --mm-per-unit); distances are in mm when "
                  "the unit is known, in model units (\"units\") otherwise");
}

std::optional<double> mm_per_unit_option(const po::variables_map& vm) {
  if (!vm.count("mm-per-unit")) return std::nullopt;
  const double v = vm["mm-per-unit"].as<double>();
  if (!(v > 0) || !std::isfinite(v)) throw UsageError("--mm-per-unit must be a positive number, not " + std::to_string(v));
  return v;
}

int parse_int(const std::string& text, const std::string& option) {
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno == ERANGE || v < -2147483647L || v > 2147483647L)
    throw UsageError(option + " '" + text + "': expected an integer");
  return static_cast<int>(v);
}

std::string choice_option(const po::variables_map& vm, const char* option, std::initializer_list<const char*> choices) {
  const std::string value = vm[option].as<std::string>();
  for (const char* choice : choices)
    if (value == choice) return value;
  throw UsageError("--" + std::string(option) + " '" + value + "': expected " + or_list(choices));
}

std::vector<std::string> parse_name_list(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::vector<double> parse_double_list(const std::string& text, const std::string& option) {
  std::vector<double> values;
  for (const std::string& item : parse_name_list(text)) {
    size_t used = 0;
    double value = 0;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || !std::isfinite(value)) throw UsageError(option + ": '" + item + "' is not a number");
    values.push_back(value);
  }
  return values;
}

std::vector<int> parse_int_list(const std::string& text, const std::string& option, int minimum, bool allow_empty) {
  std::vector<int> values;
  size_t start = 0;
  while (!text.empty() && start <= text.size()) {
    const size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    int v = 0;
    try {
      v = parse_int(item, option);
    } catch (const UsageError&) {
      v = minimum - 1;
    }
    if (v < minimum)
      throw UsageError(option + " '" + text + "': expected comma-separated integers >= " + std::to_string(minimum) + ", e.g. 4,4,4,4");
    values.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (values.empty() && !allow_empty) throw UsageError(option + " needs at least one value");
  return values;
}

namespace {
bool parse_double(const std::string& text, double& value) {
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return !text.empty() && *end == '\0' && std::isfinite(value);
}
}  // namespace

std::pair<double, double> parse_range(const std::string& text, const std::string& option) {
  const size_t colon = text.find(':');
  double lo = 0, hi = 0;
  if (colon == std::string::npos || !parse_double(text.substr(0, colon), lo) || !parse_double(text.substr(colon + 1), hi) || !(lo < hi))
    throw UsageError(option + " '" + text + "': expected lo:hi with lo < hi, e.g. -3:3");
  return {lo, hi};
}

std::pair<int, double> parse_every_factor(const std::string& text, const std::string& option) {
  const size_t colon = text.find(':');
  double factor = 0;
  int every = 0;
  try {
    if (colon == std::string::npos) throw UsageError("");
    every = parse_int(text.substr(0, colon), option);
  } catch (const UsageError&) {
    every = 0;
  }
  if (every < 1 || !parse_double(text.substr(colon == std::string::npos ? 0 : colon + 1), factor) || !(factor > 0))
    throw UsageError(option + " '" + text + "': expected EVERY:FACTOR, e.g. 10:0.5");
  return {every, factor};
}

}  // namespace ledvae
