// `ledvae report`: one self-contained HTML page (CSS inline, images as base64 PNG, no network) from
// one or more study results folders: the headline numbers first, then a section per folder with its
// tables and figures, and a provenance block (program versions, command lines, file times).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <sstream>
#include <utility>

#include "analysis/csv.h"
#include "analysis/errors.h"
#include "analysis/files.h"
#include "analysis/model_directory.h"
#include "studies/options.h"
#include "studies/report.h"
#include "studies/study_data.h"
#include "studies/version.h"

namespace ledvae {

namespace fs = std::filesystem;

std::string base64_encode(const std::string& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += {table[v >> 18], table[(v >> 12) & 63], table[(v >> 6) & 63], table[v & 63]};
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    out += {table[v >> 18], table[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == bytes.size()) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8);
    out += {table[v >> 18], table[(v >> 12) & 63], table[(v >> 6) & 63], '='};
  }
  return out;
}

std::string html_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

namespace {

std::string short_number(const std::string& cell) {
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (cell.empty() || *end != '\0' || cell.find_first_not_of("0123456789.eE+-") != std::string::npos) return html_escape(cell);
  if (std::floor(v) == v && std::fabs(v) < 1e9) return cell;
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", v);
  return buffer;
}

std::string csv_table_html(const fs::path& file, size_t max_rows) {
  const CsvTable t = read_csv(file);
  std::ostringstream h;
  h << "<table><caption>" << html_escape(file.filename().string());
  if (t.rows.size() > max_rows) h << " (first " << max_rows << " of " << t.rows.size() << " rows)";
  h << "</caption><thead><tr>";
  for (const auto& c : t.header) h << "<th>" << html_escape(c) << "</th>";
  h << "</tr></thead><tbody>\n";
  for (size_t r = 0; r < t.rows.size() && r < max_rows; ++r) {
    h << "<tr>";
    for (const auto& cell : t.rows[r]) h << "<td>" << short_number(cell) << "</td>";
    h << "</tr>\n";
  }
  h << "</tbody></table>\n";
  return h.str();
}

std::string utc_time(const fs::path& file) {
  const auto ftime = fs::last_write_time(file);
  const auto system = std::chrono::time_point_cast<std::chrono::system_clock::duration>(
      ftime - fs::file_time_type::clock::now() + std::chrono::system_clock::now());
  const std::time_t t = std::chrono::system_clock::to_time_t(system);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%d %H:%M UTC", std::gmtime(&t));
  return buffer;
}

// One line of headline numbers per study, from its summary.json.
std::string headline(const nlohmann::json& s) {
  const std::string study = s.value("study", "");
  std::ostringstream h;
  if ((study == "eigenprojections" || study == "normality") && s.contains("normality")) {
    const auto& n = s["normality"];
    h << n["columns"] << " columns × " << n["rows"] << " rows; rejecting normality at q &lt; " << n["q_threshold"]
      << ": Shapiro–Wilk " << n["columns_rejecting"]["shapiro_wilk"] << ", Anderson–Darling " << n["columns_rejecting"]["anderson_darling"]
      << "; blocks (Mardia / Henze–Zirkler) " << n["blocks_rejecting"]["mardia"] << " / " << n["blocks_rejecting"]["henze_zirkler"]
      << " of " << n["blocks_tested"];
  } else if (study == "compare") {
    h << "groups by <b>" << html_escape(s.value("group", "")) << "</b> (reference " << html_escape(s.value("reference", "")) << "), "
      << html_escape(s.value("test", "")) << "; regions with q &lt; 0.05: ";
    std::string list;
    for (const auto& r : s["significant_at_q_0.05"]) list += (list.empty() ? "" : ", ") + r.get<std::string>();
    h << (list.empty() ? "none" : "<b>" + html_escape(list) + "</b>");
  } else if (study == "associate") {
    h << s["tests"] << " region × variant tests, Bonferroni threshold " << short_number(format_number(s["bonferroni_threshold"].get<double>()))
      << ": " << s["significant_bonferroni"] << " significant, " << s["significant_q_0.05"] << " at q &lt; 0.05";
  } else if (study == "profile") {
    h << html_escape(s.value("subject", "")) << " against " << s["reference_n"] << " reference subjects; above the 99th percentile: ";
    std::string list;
    for (const auto& r : s["above_99th"]) list += (list.empty() ? "" : ", ") + r.get<std::string>();
    h << (list.empty() ? "none" : "<b>" + html_escape(list) + "</b>");
  } else if (study == "traversals") {
    h << "mean in-region share of a latent's displacement " << short_number(format_number(s["mean_in_region_share"].get<double>()))
      << " (chance " << short_number(format_number(s["chance_share"].get<double>())) << ")";
    if (s.contains("mean_own_region_factor_share"))
      h << "; share of the true factors it moves that belong to its region "
        << short_number(format_number(s["mean_own_region_factor_share"].get<double>()));
  } else {
    h << "results";
  }
  return h.str();
}

}  // namespace

void write_report(const std::vector<fs::path>& folders, const fs::path& out, const std::string& title, size_t max_rows) {
  std::ostringstream body, head_lines, provenance;
  int index = 0;
  for (const fs::path& folder : folders) {
    const fs::path summary_file = folder / "summary.json";
    if (!fs::exists(summary_file)) throw InputError(folder.string() + ": no summary.json (not a study results folder)");
    nlohmann::json s;
    try {
      s = nlohmann::json::parse(read_file_bytes(summary_file));
    } catch (const nlohmann::json::exception& e) {
      throw InputError(summary_file.string() + ": not valid JSON (" + e.what() + ")");
    }
    ++index;
    const std::string study = s.value("study", "study");
    const std::string anchor = "s" + std::to_string(index);
    head_lines << "<li><a href=\"#" << anchor << "\">" << html_escape(study) << " — " << html_escape(folder.filename().string())
               << "</a>: " << headline(s) << "</li>\n";
    provenance << "<tr><td>" << html_escape(folder.string()) << "</td><td>" << html_escape(s.value("program", "")) << "</td><td><code>"
               << html_escape(s.value("command_line", "")) << "</code></td><td>" << utc_time(summary_file) << "</td></tr>\n";
    body << "<section id=\"" << anchor << "\"><h2>" << html_escape(study) << ": " << html_escape(folder.filename().string()) << "</h2>\n<p>"
         << headline(s) << "</p>\n";
    std::vector<fs::path> pngs, csvs;
    for (const auto& entry : fs::directory_iterator(folder)) {
      if (lower_extension(entry.path()) == "png") pngs.push_back(entry.path());
      const std::string name = entry.path().filename().string();
      if (name == "results.csv" || name == "blocks.csv" || name == "latents.csv" || name == "matrix.csv") csvs.push_back(entry.path());
    }
    std::sort(pngs.begin(), pngs.end());
    std::sort(csvs.begin(), csvs.end(), [](const fs::path& a, const fs::path& b) {
      return std::make_pair(a.filename() != "results.csv", a) < std::make_pair(b.filename() != "results.csv", b);
    });
    for (const fs::path& png : pngs)
      body << "<figure><img alt=\"" << html_escape(png.filename().string()) << "\" src=\"data:image/png;base64,"
           << base64_encode(read_file_bytes(png)) << "\"><figcaption>" << html_escape(png.filename().string()) << "</figcaption></figure>\n";
    for (const fs::path& csv : csvs) body << csv_table_html(csv, max_rows);
    body << "</section>\n";
  }
  write_file_atomically(out, [&](std::ostream& f) {
    f << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << html_escape(title) << "</title>\n<style>\n"
      << "body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222;line-height:1.4}"
         "h1{font-size:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}"
         "table{border-collapse:collapse;font-size:.85em;margin:1em 0}td,th{border:1px solid #ddd;padding:2px 6px;text-align:right}"
         "th{background:#f3f3f3}caption{text-align:left;font-weight:bold;padding:.3em 0}figure{display:inline-block;margin:.5em}"
         "img{max-width:520px;border:1px solid #eee}code{font-size:.85em}.headline li{margin:.3em 0}\n"
      << "</style></head><body>\n<h1>" << html_escape(title) << "</h1>\n<h2>Headline numbers</h2>\n<ul class=\"headline\">\n"
      << head_lines.str() << "</ul>\n" << body.str() << "<section><h2>Provenance</h2>\n<p>Report written by ledvae " << kLedvaeVersion
      << ".</p>\n<table><thead><tr><th>results</th><th>program</th><th>command line</th><th>written</th></tr></thead><tbody>\n"
      << provenance.str() << "</tbody></table></section>\n</body></html>\n";
  });
}

int report_command(const std::vector<std::string>& args, const std::string&) {
  po::options_description o("options");
  o.add_options()
      ("results", po::value<std::vector<std::string>>()->multitoken()->required(), "study results folders (ledvae study ... --out)")
      ("out", po::value<std::string>()->default_value("report.html"), "HTML file to write")
      ("title", po::value<std::string>()->default_value("ledvae report"), "page title")
      ("max-rows", po::value<int>()->default_value(60), "rows shown of each table");
  po::variables_map vm;
  if (!parse_options("report", "--results DIR... [--out report.html]",
                     "One self-contained HTML page (images embedded, no network) from study results folders: headline\n"
                     "numbers first, a section per folder with its figures and tables, and the provenance.", o, args, vm))
    return 0;
  std::vector<fs::path> folders;
  for (const auto& f : vm["results"].as<std::vector<std::string>>()) folders.emplace_back(f);
  if (vm["max-rows"].as<int>() < 1) throw UsageError("--max-rows must be at least 1");
  write_report(folders, vm["out"].as<std::string>(), vm["title"].as<std::string>(), static_cast<size_t>(vm["max-rows"].as<int>()));
  std::cout << "report: " << vm["out"].as<std::string>() << " (" << folders.size() << " results folders)\n";
  return 0;
}

}  // namespace ledvae
