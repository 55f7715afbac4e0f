// Subcommands that use a network: train, encode, generate.
#pragma once
#include <string>
#include <vector>

namespace ledvae {
int train_command(const std::vector<std::string>& args, const std::string& command_line);
int encode_command(const std::vector<std::string>& args, const std::string& command_line);
int evaluate_command(const std::vector<std::string>& args, const std::string& command_line);
int generate_command(const std::vector<std::string>& args, const std::string& command_line);
}  // namespace ledvae
