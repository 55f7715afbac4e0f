// `ledvae study <kind>`: the statistical studies. Each writes results.csv, summary.json and the data
// of its figures into --out (staged: the folder appears only when complete).
#pragma once
#include <string>
#include <vector>

namespace ledvae {

int study_command(const std::vector<std::string>& args, const std::string& command_line);

int eigenprojection_study(const std::vector<std::string>& args, const std::string& command_line);
int normality_study(const std::vector<std::string>& args, const std::string& command_line);
int compare_study(const std::vector<std::string>& args, const std::string& command_line);
int associate_study(const std::vector<std::string>& args, const std::string& command_line);
int profile_study(const std::vector<std::string>& args, const std::string& command_line);
int traversal_study(const std::vector<std::string>& args, const std::string& command_line);

}  // namespace ledvae
