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

#include "analysis/io/csv.h"
#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/core/hash.h"
#include "analysis/shape/model_directory.h"
#include "studies/report.h"
#include "studies/associate_study.h"
#include "studies/change_study.h"
#include "studies/compare_study.h"
#include "studies/normality_studies.h"
#include "studies/profile_study.h"
#include "studies/direct_manipulation.h"
#include "studies/latent_protocols.h"
#include "studies/locality_study.h"
#include "studies/signed_distance_study.h"
#include "studies/study_output.h"
#include "studies/traversal_study.h"
#include "studies/study_data.h"
#include "analysis/core/version.h"

namespace ledvae {

namespace fs = std::filesystem;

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

std::string bold_list(const std::vector<std::string>& names) {
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  return list.empty() ? "none" : "<b>" + html_escape(list) + "</b>";
}

std::string number(double v) { return short_number(format_number(v)); }

std::string headline(const NormalitySummary& s) {
  const NormalityCounts& n = s.normality;
  std::ostringstream h;
  h << n.columns << " columns × " << n.rows << " rows; rejecting normality at q &lt; "
    << nlohmann::json(n.q_threshold)  // as JSON prints it (shortest round trip)
    << ": Shapiro–Wilk " << n.columns_rejecting.shapiro_wilk << ", Anderson–Darling " << n.columns_rejecting.anderson_darling
    << "; blocks (Mardia / Henze–Zirkler) " << n.blocks_rejecting.mardia << " / " << n.blocks_rejecting.henze_zirkler
    << " of " << n.blocks_tested;
  return h.str();
}

std::string headline(const CompareSummary& s) {
  std::string h = "groups by <b>" + html_escape(s.group) + "</b> (reference " + html_escape(s.reference) + "), " + html_escape(s.test) +
                  "; regions with q &lt; 0.05: " + bold_list(s.significant_at_q_0_05);
  for (const auto& [level, map] : s.effect_maps)
    h += "; largest effect of " + html_escape(level) + " " + number(map.max_abs_displacement) + " " + html_escape(s.unit);
  return h;
}

std::string headline(const AssociateSummary& s) {
  std::string h = std::to_string(s.join.analysed) + " subjects, " + std::to_string(s.variants.tested) + " variants × " + std::to_string(s.regions) +
                  " regions (+ omnibus); Bonferroni " + number(s.bonferroni_threshold) + ": " + std::to_string(s.significant_bonferroni) +
                  " significant region tests";
  double low = 1e300, high = -1e300;
  long long genome_wide = 0;
  for (const GwasTestSummary& t : s.per_test) {
    low = std::min(low, t.lambda_gc);
    high = std::max(high, t.lambda_gc);
    genome_wide += t.genome_wide_hits;
  }
  if (!s.per_test.empty()) h += "; λ<sub>GC</sub> " + number(low) + "–" + number(high);
  h += "; " + std::to_string(genome_wide) + " genome-wide tests, " + std::to_string(s.leads.size()) + " lead variants";
  if (!s.leads.empty())
    h += " (strongest <b>" + html_escape(s.leads.front().id) + "</b> in " + html_escape(s.leads.front().test) + ", p " + number(s.leads.front().p) + ")";
  return h;
}

std::string headline(const ProfileSummary& s) {
  return html_escape(s.subject) + " against " + std::to_string(s.reference_n) + " reference subjects; above the 99th percentile: " +
         bold_list(s.above_99th) + "; deviating (Holm across regions, 5 %): " + bold_list(s.deviating) +
         "; largest displacement from the reference mean " + number(s.max_abs_displacement) + " " + html_escape(s.unit);
}

std::string headline(const ChangeSummary& s) {
  return "change between two scans against " + std::to_string(s.retest_n) + " test-retest subjects; changed beyond the noise (Holm across regions, 5 %): " +
         bold_list(s.changed) + "; largest vertex change " + number(s.max_displacement) + " " + html_escape(s.unit) +
         (s.unreliable_registration.empty() ? std::string() : "; registration not vouched for in " + bold_list(s.unreliable_registration));
}

std::string headline(const TraversalSummary& s) {
  std::string h = "mean in-region share of a latent's displacement " + number(s.mean_in_region_share) + " (chance " +
                  number(s.chance_share) + "), its own region moving " + number(s.mean_own_region_distance) + " " + html_escape(s.unit) +
                  " on average";
  if (s.mean_own_region_factor_share)
    h += "; share of the true factors it moves that belong to its region " + number(*s.mean_own_region_factor_share);
  return h;
}

std::string headline(const LocalitySummary& s) {
  std::string h = "off-diagonal share of the code change when one region moves";
  for (const LocalityCodes& c : s.codes)
    h += "; <b>" + html_escape(c.codes) + (c.codes == "mu" && !s.encoder.empty() ? " (" + html_escape(s.encoder) + " encoder)" : "") +
         "</b> " + number(100 * c.off_diagonal_share) + " %" +
         (c.largest_leak > 0 ? " (largest leak " + number(c.largest_leak) + " sd, " + html_escape(c.largest_leak_from) + " → " +
                                   html_escape(c.largest_leak_to) + ")"
                             : " (no leak)");
  if (!s.agreement.empty()) h += "; smallest corr(mu, zhat) " + number(s.smallest_agreement);
  return h;
}

std::string headline(const LatentPairSummary& s) {
  return s.from + " to " + s.to + ": mean in-region share of each region's step " + number(s.mean_in_region_share) + " (chance " +
         number(s.chance_share) + ")";
}

std::string headline(const ManipulationSummary& s) {
  return std::to_string(s.vertices) + " vertices moved from " + number(s.mean_distance_before) + " to " + number(s.mean_distance_after) +
         " " + s.unit + " of their targets; displacement outside the edited regions " + number(s.outside_to_inside) + " of that inside";
}

std::string headline(const SignedDistanceSummary& s) {
  std::string h = "linear read-out of the test shapes (PCA " + number(s.pca_readout_error) + ")";
  for (const VariantMeasures& v : s.variants)
    h += "; <b>" + html_escape(v.variant) + "</b> " + number(v.readout_error) + ", Shapiro–Wilk rejects " +
         std::to_string(v.shapiro_rejections) + " of " + std::to_string(v.components) + ", retest " + number(v.retest_mean_sd) + " sd";
  return h;
}

// One line of headline numbers per study, read from its summary.json through the study's summary type.
std::string headline(const nlohmann::json& s, StudyKind study) {
  switch (study) {
    case StudyKind::Eigenprojections:
    case StudyKind::Normality: return headline(s.get<NormalitySummary>());
    case StudyKind::Compare: return headline(s.get<CompareSummary>());
    case StudyKind::Associate: return headline(s.get<AssociateSummary>());
    case StudyKind::Profile: return headline(s.get<ProfileSummary>());
    case StudyKind::Traversals: return headline(s.get<TraversalSummary>());
    case StudyKind::SignedDistance: return headline(s.get<SignedDistanceSummary>());
    case StudyKind::Locality: return headline(s.get<LocalitySummary>());
    case StudyKind::Interpolate:
    case StudyKind::Swap: return headline(s.get<LatentPairSummary>());
    case StudyKind::Manipulate: return headline(s.get<ManipulationSummary>());
    case StudyKind::Change: return headline(s.get<ChangeSummary>());
    case StudyKind::Normative:
      return "normative model of " + std::to_string(s.at("blocks").size()) + " blocks over " + html_escape(s.at("age").get<std::string>()) + " " +
             number(s.at("age_min").get<double>()) + "–" + number(s.at("age_max").get<double>()) + " from " +
             std::to_string(s.at("reference_n").get<std::size_t>()) + " reference subjects";
  }
  return "results";
}

}  // namespace

namespace {

// The figures (embedded) and tables of one results folder.
std::string folder_contents_html(const fs::path& folder, size_t max_rows) {
  std::vector<fs::path> pngs, csvs;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (lower_extension(entry.path()) == "png") pngs.push_back(entry.path());
    const std::string name = entry.path().filename().string();
    if (name == "results.csv" || name == "blocks.csv" || name == "latents.csv" || name == "agreement.csv" || name == "regions.csv" ||
        (name.rfind("matrix", 0) == 0 && lower_extension(entry.path()) == "csv"))
      csvs.push_back(entry.path());
  }
  std::sort(pngs.begin(), pngs.end());
  std::sort(csvs.begin(), csvs.end(), [](const fs::path& a, const fs::path& b) {
    return std::make_pair(a.filename() != "results.csv", a) < std::make_pair(b.filename() != "results.csv", b);
  });
  std::ostringstream body;
  for (const fs::path& png : pngs)
    body << "<figure><img alt=\"" << html_escape(png.filename().string()) << "\" src=\"data:image/png;base64,"
         << base64_encode(read_file_bytes(png)) << "\"><figcaption>" << html_escape(png.filename().string()) << "</figcaption></figure>\n";
  for (const fs::path& csv : csvs) body << csv_table_html(csv, max_rows);
  return body.str();
}

struct ReportParts {
  std::ostringstream body, head_lines, provenance;
};

void add_folder(const fs::path& folder, int index, size_t max_rows, ReportParts& parts) {
  const nlohmann::json s = read_study_summary(folder);
  StudyHeader header;
  std::string line;
  try {
    header = s.get<StudyHeader>();
    line = headline(s, header.study);
  } catch (const nlohmann::json::exception& e) {
    throw InputError((folder / "summary.json").string() + ": not a summary this program wrote (" + e.what() + ")");
  } catch (const InputError& e) {
    throw InputError((folder / "summary.json").string() + ": not a summary this program wrote (" + e.what() + ")");
  }
  const std::string anchor = "s" + std::to_string(index), name = html_escape(folder.filename().string());
  parts.head_lines << "<li><a href=\"#" << anchor << "\">" << study_kind_name(header.study) << " — " << name << "</a>: " << line << "</li>\n";
  parts.provenance << "<tr><td>" << html_escape(folder.string()) << "</td><td>" << html_escape(header.program) << "</td><td><code>"
                   << html_escape(header.command_line) << "</code></td><td>" << utc_time(folder / "summary.json") << "</td></tr>\n";
  parts.body << "<section id=\"" << anchor << "\"><h2>" << study_kind_name(header.study) << ": " << name << "</h2>\n<p>" << line << "</p>\n"
             << folder_contents_html(folder, max_rows) << "</section>\n";
}

}  // namespace

void write_report(const std::vector<fs::path>& folders, const fs::path& out, const std::string& title, size_t max_rows) {
  ReportParts parts;
  int index = 0;
  for (const fs::path& folder : folders) add_folder(folder, ++index, max_rows, parts);
  write_file_atomically(out, [&](std::ostream& f) {
    f << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << html_escape(title) << "</title>\n<style>\n"
      << "body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222;line-height:1.4}"
         "h1{font-size:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}"
         "table{border-collapse:collapse;font-size:.85em;margin:1em 0}td,th{border:1px solid #ddd;padding:2px 6px;text-align:right}"
         "th{background:#f3f3f3}caption{text-align:left;font-weight:bold;padding:.3em 0}figure{display:inline-block;margin:.5em}"
         "img{max-width:520px;border:1px solid #eee}code{font-size:.85em}.headline li{margin:.3em 0}\n"
      << "</style></head><body>\n<h1>" << html_escape(title) << "</h1>\n<h2>Headline numbers</h2>\n<ul class=\"headline\">\n"
      << parts.head_lines.str() << "</ul>\n" << parts.body.str() << "<section><h2>Provenance</h2>\n<p>Report written by ledvae "
      << kLedvaeVersion << ".</p>\n<table><thead><tr><th>results</th><th>program</th><th>command line</th><th>written</th></tr></thead><tbody>\n"
      << parts.provenance.str() << "</tbody></table></section>\n</body></html>\n";
  });
}

}  // namespace ledvae
