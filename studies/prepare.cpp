#include "studies/prepare.h"

#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "analysis/coordinate_cache.h"
#include "analysis/csv.h"
#include "analysis/errors.h"
#include "analysis/files.h"
#include "analysis/laplacian.h"
#include "analysis/model_directory.h"
#include "analysis/parallel.h"
#include "analysis/progress.h"
#include "analysis/sha256.h"
#include "studies/version.h"

namespace ledvae {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

nlohmann::json parameter_block(const PrepareOptions& o) {
  nlohmann::json p;
  p["kappa"] = o.selection.kappa;
  p["eigen_k"] = o.eigen_k;
  p["max_variance"] = o.selection.max_variance;
  p["standardise"] = o.selection.standardise;
  p["remove_first"] = o.selection.remove_first;
  p["include_contours"] = o.template_options.include_contours;
  p["split"] = o.split.text();
  p["sampling"] = o.sampling;
  p["spiral_length"] = o.spiral_length;
  p["dilation"] = o.dilation;
  p["palette_sha256"] = o.template_options.palette.empty() ? "" : sha256_hex(read_file_bytes(o.template_options.palette));
  p["labels_sha256"] = o.template_options.labels.empty() ? "" : sha256_hex(read_file_bytes(o.template_options.labels));
  return p;
}

// A model directory may be replaced when it was prepared from the same template and parameters, or
// with --force. Anything else that is in the way is refused.
void check_output_folder(const PrepareOptions& o, const std::string& sha, const nlohmann::json& parameters) {
  if (!fs::exists(o.out) || o.force) return;
  if (!fs::is_directory(o.out)) throw InputError(o.out.string() + ": exists and is not a folder");
  if (fs::is_empty(o.out)) return;
  if (!fs::exists(o.out / "model.json"))
    throw InputError(o.out.string() + ": folder is not empty and is not a model directory (use --force to replace it)");
  const nlohmann::json old = read_model_manifest(o.out);
  if (old.value("/template/sha256"_json_pointer, std::string()) != sha)
    throw InputError(o.out.string() + ": model directory was prepared from another template (SHA-256 " +
                     old.value("/template/sha256"_json_pointer, std::string("?")) + "); use --force to replace it");
  if (old.value("parameters", nlohmann::json()) != parameters)
    throw InputError(o.out.string() + ": model directory was prepared with other parameters (" +
                     old.value("parameters", nlohmann::json()).dump() + "); use --force to replace it");
}

}  // namespace

PrepareReport prepare_model(const PrepareOptions& o) {
  const auto start = Clock::now();
  const int threads = o.threads > 0 ? o.threads : hardware_threads();
  PrepareReport report;
  const Template t = load_template(o.template_file, o.template_options);
  const Dataset dataset = o.subjects_csv.empty() ? list_mesh_folder(o.data_folder) : read_subjects_csv(o.subjects_csv);
  const nlohmann::json parameters = parameter_block(o);
  check_output_folder(o, t.sha256, parameters);
  const std::vector<SplitPart> parts = assign_split(dataset.entries.size(), o.split);
  std::vector<char> is_train(parts.size());
  for (size_t i = 0; i < parts.size(); ++i) {
    is_train[i] = parts[i] == SplitPart::Train;
    (parts[i] == SplitPart::Train ? report.train : parts[i] == SplitPart::Val ? report.val : report.test)++;
  }
  report.subjects = static_cast<int>(parts.size());
  if (report.train < 2)
    throw InputError(dataset.source.string() + ": " + std::to_string(report.subjects) + " meshes give " +
                     std::to_string(report.train) + " training meshes with split " + o.split.text() +
                     "; at least 2 are needed");

  // K per region (clamped to N - 1) must leave room for kappa components: checked before any work.
  const int regions = t.region_count();
  std::vector<Eigenbasis> bases(static_cast<size_t>(regions));
  report.regions.resize(static_cast<size_t>(regions));
  std::vector<std::vector<int>> region_vertices;
  for (const Region& r : t.regions()) region_vertices.push_back(r.feature);
  for (int r = 0; r < regions; ++r) {
    RegionSummary& s = report.regions[r];
    s.name = t.regions()[r].name;
    s.vertices = static_cast<int>(region_vertices[r].size());
    s.eigen_k = clamp_eigen_count(o.eigen_k, s.vertices, &s.clamped);
    if (s.clamped)
      std::fprintf(stderr, "warning: region '%s' has %d vertices: K clamped from %d to %d\n", s.name.c_str(),
                   s.vertices, o.eigen_k, s.eigen_k);
  }
  for (const RegionSummary& s : report.regions)
    if (o.selection.kappa + o.selection.remove_first > s.eigen_k)
      throw InputError(o.template_file.string() + ": region '" + s.name + "' has " + std::to_string(s.vertices) +
                       " vertices, so K = " + std::to_string(s.eigen_k) + " < kappa + remove-first = " +
                       std::to_string(o.selection.kappa + o.selection.remove_first) +
                       " (lower --kappa, or --include-contours)");

  StagedDirectory staged(o.out, true);
  // One pass over the meshes (first, so that bad data is reported before any long computation):
  // the coordinate cache and the training mean/std.
  auto read_start = Clock::now();
  const fs::path cache = staged.path() / "coordinates.npy";
  const VertexStatistics stats = build_coordinate_cache(dataset, t.vertex_count(), is_train, cache, threads);
  report.read_seconds = seconds_since(read_start);

  // Local eigenbases of every region (independent, so in parallel; each is deterministic).
  auto eigen_start = Clock::now();
  parallel_for(regions, threads, [&](long long r) {
    bases[r] = laplacian_eigenbasis(kirchhoff_laplacian(region_vertices[r], t.adjacency), report.regions[r].eigen_k);
    int components = 0;
    subgraph_components(region_vertices[r], t.adjacency, &components);
    report.regions[r].components = components;
  });
  report.eigen_seconds = seconds_since(eigen_start);

  // Second pass over the training meshes (memory-mapped): the local eigenprojection moments.
  auto fit_start = Clock::now();
  LocalEigenbasisFitter fitter(region_vertices, bases, t.normals);
  {
    const CoordinateCache coordinates(cache);
    Progress progress("fitting local eigenprojections", report.train);
    for (long long s = 0; s < coordinates.subject_count(); ++s) {
      if (is_train[s]) {
        fitter.add(coordinates.subject(s) - stats.mean);
        progress.advance();
      }
      if (s % 32 == 31) coordinates.release(s - 31, s + 1);
    }
  }
  std::vector<std::string> names;
  for (const auto& r : report.regions) names.push_back(r.name);
  std::vector<RegionFitReport> fit_reports;
  PreparedModel model;
  model.local_bases = fitter.finish(o.selection, names, &fit_reports);
  report.fit_seconds = seconds_since(fit_start);

  // The pooling hierarchy on the template (the mean shape to 0.04 mm, METHOD §8.6) and its spirals.
  auto hierarchy_start = Clock::now();
  model.hierarchy = build_hierarchy(t.mesh, o.sampling);
  for (size_t l = 0; l < o.sampling.size(); ++l)
    model.spirals.push_back(compute_spirals(model.hierarchy.meshes[l], o.spiral_length, o.dilation));
  for (const Mesh& m : model.hierarchy.meshes) report.level_vertices.push_back(m.vertex_count());
  for (size_t l = 0; l < model.hierarchy.levels.size(); ++l)
    if (model.hierarchy.levels[l].mesh.vertex_count() > model.hierarchy.levels[l].target_vertices)
      std::fprintf(stderr, "warning: hierarchy level %zu keeps %d vertices, %d more than ceil(N/%d) (link condition)\n",
                   l + 1, model.hierarchy.levels[l].mesh.vertex_count(),
                   model.hierarchy.levels[l].mesh.vertex_count() - model.hierarchy.levels[l].target_vertices, o.sampling[l]);
  report.hierarchy_seconds = seconds_since(hierarchy_start);

  // The model directory.
  const std::string ext = lower_extension(o.template_file);
  const std::string template_name = "template." + ext;
  fs::copy_file(o.template_file, staged.path() / template_name);
  fs::permissions(staged.path() / template_name, fs::perms::owner_read | fs::perms::owner_write, fs::perm_options::add);
  write_file_atomically(staged.path() / "split.csv", [&](std::ostream& out) {
    out << "subject,file,split\n";
    for (size_t i = 0; i < dataset.entries.size(); ++i)
      out << csv_escape(dataset.entries[i].subject) << ',' << csv_escape(dataset.entries[i].relative) << ','
          << split_name(parts[i]) << '\n';
  });
  model.mean = stats.mean;
  model.std = stats.std;
  model.normals = t.normals;
  model.region_names = names;
  nlohmann::json& j = model.manifest;
  j["format"] = "ledvae-model";
  j["format_version"] = kModelFormatVersion;
  j["program"] = {{"name", "ledvae"}, {"version", kLedvaeVersion}, {"command", o.command_line}};
  j["template"] = {{"file", template_name},
                   {"source", fs::absolute(o.template_file).lexically_normal().string()},
                   {"sha256", t.sha256},
                   {"vertices", t.vertex_count()},
                   {"faces", t.mesh.face_count()}};
  j["parameters"] = parameters;
  j["dataset"] = {{"source", fs::absolute(dataset.source).lexically_normal().string()},
                  {"subjects", report.subjects}, {"train", report.train}, {"val", report.val}, {"test", report.test},
                  {"split_file", "split.csv"}, {"coordinates", "coordinates.npy"}};
  j["normalisation"] = {{"mean", "mean.npy"}, {"std", "std.npy"}, {"normals", "normals.npy"},
                        {"std_floor", 1e-8}, {"training_meshes", stats.count}};
  j["latent_size"] = regions * o.selection.kappa;
  j["hierarchy"] = {{"levels", o.sampling.size()}, {"sampling", o.sampling}, {"vertices", report.level_vertices},
                    {"spiral_length", o.spiral_length}, {"dilation", o.dilation}, {"folder", "hierarchy"}};
  j["regions"] = nlohmann::json::array();
  for (int r = 0; r < regions; ++r) {
    RegionSummary& s = report.regions[r];
    const LocalEigenbasis& b = model.local_bases[r];
    const RegionFitReport& f = fit_reports[r];
    s.selected = b.selected;
    s.eigenvalues.assign(b.eigenvalues.data(), b.eigenvalues.data() + b.eigenvalues.size());
    const double all_k = f.component_variance.sum();
    s.share_of_k = all_k > 0 ? f.selected_variance / all_k : 0;
    s.share_of_region = f.total_variance > 0 ? f.selected_variance / f.total_variance : 0;
    const Region& region = t.regions()[r];
    j["regions"].push_back({{"name", s.name},
                            {"colour", {region.colour[0], region.colour[1], region.colour[2], region.colour[3]}},
                            {"vertices", s.vertices},
                            {"contour_vertices", region.contour.size()},
                            {"components", s.components},
                            {"eigen_k", s.eigen_k},
                            {"latent_slice", {r * o.selection.kappa, (r + 1) * o.selection.kappa}},
                            {"selected", s.selected},
                            {"eigenvalues", s.eigenvalues},
                            {"variance_share_of_k", s.share_of_k},
                            {"variance_share_of_region", s.share_of_region},
                            {"folder", "local_eigenbases/" + s.name}});
  }
  write_prepared_model(staged.path(), model);
  staged.commit();
  report.total_seconds = seconds_since(start);
  return report;
}

std::string format_prepare_summary(const PrepareReport& r) {
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof line, "%d meshes: %d train, %d val, %d test\n", r.subjects, r.train, r.val, r.test);
  out << line;
  std::snprintf(line, sizeof line, "%-12s %8s %5s %4s  %-34s %9s %9s\n", "region", "vertices", "comp", "K",
                "selected eigenvalues", "var of K", "var of sd");
  out << line;
  for (const RegionSummary& s : r.regions) {
    std::string values;
    for (size_t i = 0; i < s.eigenvalues.size() && i < 5; ++i) {
      char v[32];
      std::snprintf(v, sizeof v, "%s%.3g", i ? " " : "", s.eigenvalues[i]);
      values += v;
    }
    if (s.eigenvalues.size() > 5) values += " ...";
    std::snprintf(line, sizeof line, "%-12s %8d %5d %4d%s %-34s %8.1f%% %8.1f%%\n", s.name.c_str(), s.vertices,
                  s.components, s.eigen_k, s.clamped ? "*" : " ", values.c_str(), 100 * s.share_of_k,
                  100 * s.share_of_region);
    out << line;
  }
  std::string levels;
  for (int v : r.level_vertices) levels += (levels.empty() ? "" : " -> ") + std::to_string(v);
  out << "hierarchy: " << levels << " vertices\n";
  std::snprintf(line, sizeof line,
                "time: eigenbases %.2fs, reading meshes %.2fs, eigenprojection fit %.2fs, hierarchy and spirals %.2fs, "
                "total %.2fs\n",
                r.eigen_seconds, r.read_seconds, r.fit_seconds, r.hierarchy_seconds, r.total_seconds);
  out << line;
  return out.str();
}

}  // namespace ledvae
