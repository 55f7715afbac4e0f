// `ledvae report`: a self-contained HTML page from study results folders (see report.cpp).
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace ledvae {

std::string html_escape(const std::string& text);
void write_report(const std::vector<std::filesystem::path>& folders, const std::filesystem::path& out, const std::string& title,
                  size_t max_rows);

}  // namespace ledvae
