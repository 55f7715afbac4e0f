// `ledvae bench`: benchmarks of the heavy steps (see bench.cpp).
#pragma once
#include <string>
#include <vector>

namespace ledvae {
int bench_command(const std::vector<std::string>& args, const std::string& command_line);
}
