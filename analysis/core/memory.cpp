#include "analysis/core/memory.h"

#include <sys/resource.h>

#include <cstdio>
#include <regex>

namespace ledvae {

std::optional<std::uint64_t> address_space_limit_bytes() {
  rlimit limit{};
  if (getrlimit(RLIMIT_AS, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY) return std::nullopt;
  return static_cast<std::uint64_t>(limit.rlim_cur);
}

std::uint64_t peak_resident_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<std::uint64_t>(usage.ru_maxrss) * 1024u;  // Linux reports KiB
}

std::string format_bytes(std::uint64_t bytes) {
  const char* units[] = {"bytes", "KiB", "MiB", "GiB", "TiB"};
  double value = static_cast<double>(bytes);
  int unit = 0;
  while (value >= 1024 && unit < 4) {
    value /= 1024;
    ++unit;
  }
  char text[32];
  if (unit == 0) std::snprintf(text, sizeof text, "%llu bytes", static_cast<unsigned long long>(bytes));
  else std::snprintf(text, sizeof text, value < 10 ? "%.1f %s" : "%.0f %s", value, units[unit]);
  return text;
}

bool is_allocation_failure(const std::string& message, std::uint64_t* requested) {
  if (message == "std::bad_alloc" || message.rfind("std::bad_array_new_length", 0) == 0) return true;
  static const std::regex torch_refusal("can't allocate memory: you tried to allocate ([0-9]+) bytes");
  std::smatch m;
  if (!std::regex_search(message, m, torch_refusal)) return false;
  if (requested) *requested = std::stoull(m[1].str());
  return true;
}

std::string out_of_memory_message(std::uint64_t requested) {
  std::string text = "out of memory: ";
  text += requested > 0 ? "an allocation of " + format_bytes(requested) + " failed" : "an allocation failed";
  text += " with a peak of " + format_bytes(peak_resident_bytes()) + " resident";
  if (const auto limit = address_space_limit_bytes())
    text += ", under an address-space limit of " + format_bytes(*limit) + " (ulimit -v); raise the limit";
  else
    text += "; free memory on this machine";
  text += ", or ask for less (a smaller --batch-size, fewer --threads, a coarser template). What was being written was left out";
  return text;
}

}  // namespace ledvae
