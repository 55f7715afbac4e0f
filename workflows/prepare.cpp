#include "workflows/prepare.h"

#include "analysis/io/landmarks.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "analysis/shape/coordinate_cache.h"
#include "analysis/io/csv.h"
#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/geometry/laplacian.h"
#include "analysis/shape/model_directory.h"
#include "analysis/core/parallel.h"
#include "analysis/core/progress.h"
#include "analysis/core/hash.h"
#include "analysis/core/version.h"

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
  p["signed_distance"] = signed_distance_name(o.signed_distance);
  p["std_floor_fraction"] = o.std_floor_fraction;
  if (o.mm_per_unit) p["mm_per_unit"] = *o.mm_per_unit;
  p["include_contours"] = o.template_options.include_contours;
  p["split"] = o.split.text();
  p["sampling"] = o.sampling;
  p["spiral_length"] = o.spiral_length;
  p["dilation"] = o.dilation;
  if (o.align_training) p["align_training"] = "procrustes";  // absent: the meshes' own frame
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
  if (!ModelDirectory(o.out).exists())
    throw InputError(o.out.string() + ": folder is not empty and is not a model directory (use --force to replace it)");
  const nlohmann::json old = ModelDirectory(o.out).read_manifest();
  if (old.value("/template/sha256"_json_pointer, std::string()) != sha)
    throw InputError(o.out.string() + ": model directory was prepared from another template (SHA-256 " +
                     old.value("/template/sha256"_json_pointer, std::string("?")) + "); use --force to replace it");
  if (old.value("parameters", nlohmann::json()) != parameters)
    throw InputError(o.out.string() + ": model directory was prepared with other parameters (" +
                     old.value("parameters", nlohmann::json()).dump() + "); use --force to replace it");
}

}  // namespace

namespace {

// Counts the split parts into the report; refuses fewer than 2 training meshes.
std::vector<char> count_split(const std::vector<SplitPart>& parts, const Dataset& dataset, const PrepareOptions& o, PrepareReport& report) {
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
  return is_train;
}

// K per region (clamped to N - 1) must leave room for kappa components: checked before any work.
void plan_regions(const PrepareOptions& o, const Template& t, PrepareReport& report) {
  report.regions.resize(static_cast<size_t>(t.region_count()));
  for (int r = 0; r < t.region_count(); ++r) {
    RegionSummary& s = report.regions[r];
    s.name = t.regions()[r].name;
    s.vertices = static_cast<int>(t.regions()[r].feature.size());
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
}

// Local eigenbases of every region (independent, so in parallel; each is deterministic).
std::vector<Eigenbasis> region_eigenbases(const Template& t, int threads, PrepareReport& report) {
  std::vector<Eigenbasis> bases(static_cast<size_t>(t.region_count()));
  parallel_for(t.region_count(), threads, [&](long long r) {
    const std::vector<int>& vertices = t.regions()[r].feature;
    bases[r] = laplacian_eigenbasis(kirchhoff_laplacian(vertices, t.adjacency), report.regions[r].eigen_k);
    int components = 0;
    subgraph_components(vertices, t.adjacency, &components);
    report.regions[r].components = components;
  });
  return bases;
}

// Second pass over the training meshes (memory-mapped): the local eigenprojection moments.
std::vector<LocalEigenbasis> fit_local_eigenbases(const PrepareOptions& o, const Template& t, std::vector<Eigenbasis> bases,
                                                  const ModelDirectory& dir, const std::vector<char>& is_train,
                                                  const Vertices& mean, PrepareReport& report,
                                                  std::vector<RegionFitReport>& fit_reports) {
  std::vector<std::vector<int>> region_vertices;
  std::vector<std::string> names;
  for (const Region& r : t.regions()) {
    region_vertices.push_back(r.feature);
    names.push_back(r.name);
  }
  LocalEigenbasisFitter fitter(region_vertices, std::move(bases), t.normals, o.signed_distance);
  {
    const CoordinateCache coordinates(dir.coordinates_file());
    ProgressBar progress("fitting local eigenprojections", report.train);
    for (long long s = 0; s < coordinates.subject_count(); ++s) {
      if (is_train[s]) {
        fitter.add(coordinates.subject(s) - mean);
        progress.advance();
      }
      if (s % 32 == 31) coordinates.release(s - 31, s + 1);
    }
  }
  return fitter.finish(o.selection, names, &fit_reports);
}

// The pooling hierarchy on the template (its vertices never move, so the levels are selections of
// template vertices) and the spirals of every level.
void build_pooling(const PrepareOptions& o, const Template& t, PreparedModel& model, PrepareReport& report) {
  model.hierarchy = build_hierarchy(t.mesh, o.sampling);
  for (size_t l = 0; l < o.sampling.size(); ++l)
    model.spirals.push_back(compute_spirals(model.hierarchy.meshes[l], o.spiral_length, o.dilation));
  for (const Mesh& m : model.hierarchy.meshes) report.level_vertices.push_back(m.vertex_count());
  for (size_t l = 0; l < model.hierarchy.levels.size(); ++l)
    if (model.hierarchy.levels[l].mesh.vertex_count() > model.hierarchy.levels[l].target_vertices)
      std::fprintf(stderr, "warning: hierarchy level %zu keeps %d vertices, %d more than ceil(N/%d) (link condition)\n",
                   l + 1, model.hierarchy.levels[l].mesh.vertex_count(),
                   model.hierarchy.levels[l].mesh.vertex_count() - model.hierarchy.levels[l].target_vertices, o.sampling[l]);
}

std::string relative_name(const ModelDirectory& dir, const fs::path& file) { return file.lexically_relative(dir.root()).generic_string(); }

// The region table of model.json; fills the report's selection and variance shares.
nlohmann::json region_table(const PrepareOptions& o, const Template& t, const PreparedModel& model, const ModelDirectory& dir,
                            const std::vector<RegionFitReport>& fit_reports, PrepareReport& report) {
  nlohmann::json table = nlohmann::json::array();
  for (int r = 0; r < t.region_count(); ++r) {
    RegionSummary& s = report.regions[r];
    const LocalEigenbasis& b = model.local_bases[r];
    const RegionFitReport& f = fit_reports[r];
    s.selected = b.selected;
    s.eigenvalues.assign(b.eigenvalues.data(), b.eigenvalues.data() + b.eigenvalues.size());
    const double all_k = f.component_variance.sum();
    s.share_of_k = all_k > 0 ? f.selected_variance / all_k : 0;
    s.share_of_region = f.total_variance > 0 ? f.selected_variance / f.total_variance : 0;
    const Region& region = t.regions()[r];
    table.push_back({{"name", s.name},
                     {"colour", {region.colour[0], region.colour[1], region.colour[2], region.colour[3]}},
                     {"vertices", s.vertices},
                     {"contour_vertices", region.contour.size()},
                     {"components", s.components},
                     {"eigen_k", s.eigen_k},
                     {"latent_slice", {r * o.selection.kappa, (r + 1) * o.selection.kappa}},
                     {"selected", s.selected},
                     {"field_channels", b.channels},
                     {"eigenvalues", s.eigenvalues},
                     {"variance_share_of_k", s.share_of_k},
                     {"variance_share_of_region", s.share_of_region},
                     {"folder", relative_name(dir, dir.local_basis_folder(s.name))}});
  }
  return table;
}

nlohmann::json model_manifest(const PrepareOptions& o, const Template& t, const Dataset& dataset, const ModelDirectory& dir,
                              const nlohmann::json& parameters, long long training_meshes, const PrepareReport& report) {
  nlohmann::json j;
  j["format"] = "ledvae-model";
  j["format_version"] = kModelFormatVersion;
  j["program"] = {{"name", "ledvae"}, {"version", kLedvaeVersion}, {"command", o.command_line}};
  j["template"] = {{"file", ModelDirectory::template_name(o.template_file)},
                   {"source", fs::absolute(o.template_file).lexically_normal().string()},
                   {"sha256", t.sha256},
                   {"vertices", t.vertex_count()},
                   {"faces", t.mesh.face_count()}};
  j["parameters"] = parameters;
  j["dataset"] = {{"source", fs::absolute(dataset.source).lexically_normal().string()},
                  {"subjects", report.subjects}, {"train", report.train}, {"val", report.val}, {"test", report.test},
                  {"split_file", relative_name(dir, dir.split_file())}, {"coordinates", relative_name(dir, dir.coordinates_file())}};
  j["normalisation"] = {{"mean", relative_name(dir, dir.mean_file())}, {"std", relative_name(dir, dir.std_file())},
                        {"normals", relative_name(dir, dir.normals_file())}, {"std_floor", 1e-8}, {"training_meshes", training_meshes}};
  j["latent_size"] = t.region_count() * o.selection.kappa;
  j["hierarchy"] = {{"levels", o.sampling.size()}, {"sampling", o.sampling}, {"vertices", report.level_vertices},
                    {"spiral_length", o.spiral_length}, {"dilation", o.dilation},
                    {"folder", relative_name(dir, dir.hierarchy_folder())}};
  return j;
}

// Vertices that barely move across the training set (a region's faded border, a scanner-fixed neck)
// have a tiny std: standardised by it, 0.2 mm of scanner noise becomes tens of standard deviations at
// the encoder's input, and the reconstruction loss weighs those vertices most. Returns the floor.
double floor_standard_deviations(Vertices& std, double fraction) {
  if (fraction <= 0) return 1e-8;
  std::vector<double> values(std.data(), std.data() + std.size());
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  const double floor = std::max(1e-8, fraction * values[values.size() / 2]);
  std = std.cwiseMax(floor);
  return floor;
}

void copy_template(const PrepareOptions& o, const ModelDirectory& dir) {
  const fs::path copy = dir.root() / ModelDirectory::template_name(o.template_file);
  fs::copy_file(o.template_file, copy);
  fs::permissions(copy, fs::perms::owner_read | fs::perms::owner_write, fs::perm_options::add);
}

}  // namespace

void check_prepare_options(const PrepareOptions& p) {
  if (!(p.std_floor_fraction >= 0 && p.std_floor_fraction <= 1)) throw UsageError("--std-floor must be in [0, 1]");
  if (p.mm_per_unit && !(*p.mm_per_unit > 0)) throw UsageError("--mm-per-unit must be positive");
  if (p.eigen_k < 1) throw UsageError("--eigen-k must be at least 1");
  if (p.selection.kappa < 1) throw UsageError("--kappa must be at least 1");
  if (p.selection.remove_first < 0) throw UsageError("--remove-first must be non-negative");
  if (p.spiral_length < 1 || p.dilation < 1) throw UsageError("--spiral-length and --dilation must be at least 1");
  for (int factor : p.sampling)
    if (factor < 1) throw UsageError("--sampling: every pooling factor must be at least 1");
}

PrepareReport prepare_model(const PrepareOptions& o) {
  check_prepare_options(o);
  const auto start = Clock::now();
  const int threads = resolve_threads(o.threads);
  PrepareReport report;
  const Template t = load_template(o.template_file, o.template_options);
  const std::optional<TemplateLandmarks> landmarks =
      o.template_landmarks.empty() ? std::nullopt : std::optional(read_template_landmarks(o.template_landmarks, t.vertex_count()));
  const Dataset dataset = o.subjects_csv.empty() ? list_mesh_folder(o.data_folder) : read_subjects_csv(o.subjects_csv);
  const nlohmann::json parameters = parameter_block(o);
  check_output_folder(o, t.sha256, parameters);
  const std::vector<SplitPart> parts = assign_split(dataset.entries.size(), o.split);
  const std::vector<char> is_train = count_split(parts, dataset, o, report);
  plan_regions(o, t, report);

  StagedDirectory staged(o.out, true);
  const ModelDirectory dir(staged.path());
  // One pass over the meshes (first, so that bad data is reported before any long computation):
  // the coordinate cache and the training mean/std.
  auto read_start = Clock::now();
  VertexStatistics stats = build_coordinate_cache(dataset, t.vertex_count(), is_train, dir.coordinates_file(), threads);
  if (o.align_training) stats = align_coordinate_cache(dir.coordinates_file(), is_train, threads, &report.procrustes_iterations);
  const double std_floor = floor_standard_deviations(stats.std, o.std_floor_fraction);
  report.read_seconds = seconds_since(read_start);
  auto eigen_start = Clock::now();
  std::vector<Eigenbasis> bases = region_eigenbases(t, threads, report);
  report.eigen_seconds = seconds_since(eigen_start);
  auto fit_start = Clock::now();
  std::vector<RegionFitReport> fit_reports;
  PreparedModel model;
  model.signed_distance = o.signed_distance;
  model.local_bases = fit_local_eigenbases(o, t, std::move(bases), dir, is_train, stats.mean, report, fit_reports);
  report.fit_seconds = seconds_since(fit_start);
  auto hierarchy_start = Clock::now();
  build_pooling(o, t, model, report);
  report.hierarchy_seconds = seconds_since(hierarchy_start);

  copy_template(o, dir);
  if (landmarks) write_template_landmarks(dir.landmarks_file(), *landmarks);
  std::vector<std::string> part_names;
  for (SplitPart p : parts) part_names.push_back(split_name(p));
  dir.write_split(dataset, part_names);
  model.mean = stats.mean;
  model.std = stats.std;
  model.normals = t.normals;
  for (const auto& r : report.regions) model.region_names.push_back(r.name);
  model.manifest = model_manifest(o, t, dataset, dir, parameters, stats.count, report);
  model.manifest["normalisation"]["std_floor"] = std_floor;
  if (landmarks) model.manifest["template_landmarks"] = {{"file", dir.landmarks_file().filename().string()}, {"count", landmarks->names.size()}};
  model.manifest["regions"] = region_table(o, t, model, dir, fit_reports, report);
  write_prepared_model(dir, model);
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
