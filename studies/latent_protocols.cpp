#include "studies/latent_protocols.h"

#include <cstdio>
#include <memory>

#include "analysis/core/errors.h"
#include "analysis/io/mesh_io.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/model_directory.h"
#include "analysis/shape/regions.h"
#include "encoder/trained_model.h"
#include "studies/json_fields.h"
#include "studies/study_data.h"
#include "viz/render.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

template <class F> void fields(RegionStep& s, const F& f) {
  f("region", s.region), f("in_region_share", s.in_region_share), f("region_mean_displacement", s.region_mean_displacement),
      f("target_distance_in_region", s.target_distance_in_region);
}

template <class F> void fields(LatentPairSummary& s, const F& f) {
  f("model", s.model), f("from", s.from), f("to", s.to), f("unit", s.unit), f("mm_per_unit", s.mm_per_unit),
      f("from_to_distance", s.from_to_distance), f("chance_share", s.chance_share), f("mean_in_region_share", s.mean_in_region_share),
      f("regions", s.regions);
}

}  // namespace

LEDVAE_JSON_FROM_FIELDS(RegionStep)

void to_json(nlohmann::json& j, const LatentPairSummary& s) {
  j = s.header;
  fields(for_writing(s), JsonWriter{j});
  if (s.steps > 0) j["steps"] = s.steps;  // interpolate
}
void from_json(const nlohmann::json& j, LatentPairSummary& s) {
  j.get_to(s.header);
  fields(s, JsonReader{j});
  s.steps = j.value("steps", 0);
}

namespace {

// The model, the two subjects' meshes and codes, and the unit distances are given in.
struct SubjectPair {
  std::unique_ptr<TrainedModel> model;
  DistanceUnit unit;
  std::string from, to;
  Eigen::RowVectorXd z_from, z_to;
  Vertices g_from, g_to;  // G(z_from), G(z_to)
};

enum class DefaultPair { FirstAndFarthest, FirstTwo };

size_t subject_index(const SplitSubjects& split, const std::string& name, const std::string& option, const std::string& part) {
  for (size_t i = 0; i < split.names.size(); ++i)
    if (split.names[i] == name) return i;
  throw UsageError(option + " " + name + " is not a subject of the model's " + part + " split (" + std::to_string(split.names.size()) +
                   " subjects, the first " + (split.names.empty() ? std::string("-") : split.names.front()) + "); see --split");
}

void check_options(const LatentPairOptions& o) {
  if (o.split != "train" && o.split != "val" && o.split != "test") throw UsageError("--split must be train, val or test, not '" + o.split + "'");
  if (o.steps < 2) throw UsageError("--steps must be at least 2 (the two ends)");
  if (o.figure_size < 64 || o.figure_size > 2000) throw UsageError("--figure-size must lie in 64..2000");
  if (!o.from.empty() && o.from == o.to) throw UsageError("--from and --to name the same subject");
}

SubjectPair load_pair(const LatentPairOptions& o, DefaultPair rule) {
  check_options(o);
  const ModelDirectory dir(o.model_dir);
  SubjectPair p;
  p.model = TrainedModel::load(dir.root(), o.device, o.threads);
  p.unit = distance_unit(o.mm_per_unit, dir.read_manifest(), o.model_dir.string());
  const SplitSubjects split = dir.split(o.split);
  if (split.names.size() < 2) throw InputError(dir.root().string() + ": the " + o.split + " split has fewer than 2 meshes");
  const CoordinateCache cache(dir.coordinates_file());
  size_t from = o.from.empty() ? 0 : subject_index(split, o.from, "--from", o.split);
  size_t to = 1;
  if (!o.to.empty()) {
    to = subject_index(split, o.to, "--to", o.split);
  } else if (rule == DefaultPair::FirstAndFarthest) {
    const Vertices start = cache.subject(split.cache_rows[from]);
    double farthest = -1;
    for (size_t i = 0; i < split.names.size(); ++i) {
      const double mse = (cache.subject(split.cache_rows[i]) - start).squaredNorm();
      if (i != from && mse > farthest) farthest = mse, to = i;
    }
  } else {
    to = from == 1 ? 0 : 1;
  }
  if (from == to) throw UsageError("--from and --to name the same subject");
  p.from = split.names[from];
  p.to = split.names[to];
  const Eigen::MatrixXd codes = p.model->encode({cache.subject(split.cache_rows[from]), cache.subject(split.cache_rows[to])});
  p.z_from = codes.row(0);
  p.z_to = codes.row(1);
  const std::vector<Vertices> ends = p.model->generate(codes);
  p.g_from = ends[0];
  p.g_to = ends[1];
  return p;
}

double mean_distance(const Vertices& a, const Vertices& b) { return (a - b).rowwise().norm().mean(); }

RegionStep measure_step(const TrainedModel& model, size_t region, const Vertices& before, const Vertices& after, const Vertices& target,
                        double scale) {
  const Eigen::RowVectorXd moved = region_means((after - before).rowwise().norm(), model.region_vertices());
  const Eigen::RowVectorXd off_target = region_means((after - target).rowwise().norm(), model.region_vertices());
  RegionStep s;
  s.region = model.region_names()[region];
  const auto r = static_cast<Eigen::Index>(region);
  s.in_region_share = moved.sum() > 0 ? moved[r] / moved.sum() : 0.0;
  s.region_mean_displacement = moved[r] * scale;
  s.target_distance_in_region = off_target[r] * scale;
  return s;
}

void write_mesh(const TrainedModel& model, const Vertices& V, const fs::path& file) {
  fs::create_directories(file.parent_path());
  Mesh m = model.template_mesh();
  m.V = V;
  write_ply(file, m);
}

LatentPairSummary start_summary(const StudyOutput& out, const LatentPairOptions& o, const SubjectPair& p) {
  LatentPairSummary s;
  s.header = out.header();
  s.model = fs::absolute(o.model_dir).lexically_normal().string();
  s.from = p.from;
  s.to = p.to;
  s.unit = p.unit.name;
  s.mm_per_unit = p.unit.mm_per_unit;
  s.from_to_distance = mean_distance(p.g_from, p.g_to) * p.unit.mm_per_unit;
  s.chance_share = 1.0 / static_cast<double>(p.model->region_names().size());
  return s;
}

void finish_regions(const StudyOutput& out, LatentPairSummary& s) {
  std::vector<std::vector<std::string>> rows;
  double share = 0;
  for (const RegionStep& r : s.regions) {
    rows.push_back({r.region, format_number(r.in_region_share), format_number(r.region_mean_displacement),
                    format_number(r.target_distance_in_region)});
    share += r.in_region_share;
  }
  s.mean_in_region_share = share / static_cast<double>(s.regions.size());
  out.write_csv("regions.csv", {"region", "in_region_share", "region_mean_displacement", "target_distance_in_region"}, rows);
}

ScalarField distance_field(const Vertices& a, const Vertices& b, double scale, double max, const std::string& title) {
  return ScalarField{(a - b).rowwise().norm() * scale, ColourMap::Sequential, max, title};
}

Mesh framing_of(const TrainedModel& model, const Vertices& V) {
  Mesh m = model.template_mesh();
  m.V = V;
  return m;
}

GridOptions grid_options(const LatentPairOptions& o, const std::string& title) {
  GridOptions g;
  g.cell_width = g.cell_height = o.figure_size;
  g.title = title;
  return g;
}

}  // namespace

LatentPairResult run_interpolation(const LatentPairOptions& o) {
  SubjectPair p = load_pair(o, DefaultPair::FirstAndFarthest);
  const TrainedModel& model = *p.model;
  StudyOutput out(o.out, o.force, StudyKind::Interpolate, o.command_line);
  const double scale = p.unit.mm_per_unit;
  LatentPairSummary s = start_summary(out, o, p);
  s.steps = o.steps;

  Eigen::MatrixXd all(o.steps, p.z_from.size());
  for (int k = 0; k < o.steps; ++k) {
    const double t = static_cast<double>(k) / (o.steps - 1);
    all.row(k) = (1 - t) * p.z_from + t * p.z_to;
  }
  const std::vector<Vertices> path = model.generate(all);
  std::vector<std::vector<std::string>> step_rows;
  for (int k = 0; k < o.steps; ++k) {
    char name[64];
    std::snprintf(name, sizeof name, "interpolation/step_%02d.ply", k);
    write_mesh(model, path[static_cast<size_t>(k)], out.folder() / name);
    step_rows.push_back({std::to_string(k), format_number(static_cast<double>(k) / (o.steps - 1)),
                         format_number(mean_distance(path[static_cast<size_t>(k)], p.g_from) * scale),
                         format_number(mean_distance(path[static_cast<size_t>(k)], p.g_to) * scale)});
  }
  out.write_csv("steps.csv", {"step", "t", "distance_to_from", "distance_to_to"}, step_rows);

  // Progressive replacement: region by region, cumulatively.
  const int kappa = model.kappa();
  const auto& names = model.region_names();
  Eigen::RowVectorXd z = p.z_from;
  std::vector<Vertices> replaced = {p.g_from};
  for (size_t r = 0; r < names.size(); ++r) {
    z.segment(static_cast<Eigen::Index>(r) * kappa, kappa) = p.z_to.segment(static_cast<Eigen::Index>(r) * kappa, kappa);
    replaced.push_back(model.generate(z).front());
    s.regions.push_back(measure_step(model, r, replaced[r], replaced[r + 1], p.g_to, scale));
    char name[256];
    std::snprintf(name, sizeof name, "replacement/after_%02zu_%s.ply", r + 1, names[r].c_str());
    write_mesh(model, replaced.back(), out.folder() / name);
  }
  finish_regions(out, s);

  if (out.figures_possible()) {
    const Mesh framing = framing_of(model, p.g_from);
    GridOptions g = grid_options(o, "interpolation from " + p.from + " to " + p.to + " (all latents)");
    std::vector<std::vector<GridCell>> cells(1);
    for (int k = 0; k < o.steps; ++k) {
      char caption[32];
      std::snprintf(caption, sizeof caption, "t = %.2f", static_cast<double>(k) / (o.steps - 1));
      cells[0].push_back({path[static_cast<size_t>(k)], model.template_mesh().C, std::nullopt, caption});
    }
    render_grid_png(framing, cells, out.folder() / "interpolation.png", g);
    out.add_figure("interpolation.png");

    g = grid_options(o, "progressive replacement of " + p.from + "'s regions by " + p.to + "'s");
    g.row_labels = {"mesh", "moved (" + p.unit.name + ")"};
    double largest = 0;
    for (size_t r = 0; r + 1 < replaced.size(); ++r) largest = std::max(largest, (replaced[r + 1] - replaced[r]).rowwise().norm().maxCoeff() * scale);
    std::vector<std::vector<GridCell>> grid(2);
    grid[0].push_back({p.g_from, model.template_mesh().C, std::nullopt, p.from});
    grid[1].push_back({p.g_from, Colours(), distance_field(p.g_to, p.g_from, scale, 0.0, "to " + p.to + " (" + p.unit.name + ")"), ""});
    for (size_t r = 0; r < names.size(); ++r) {
      grid[0].push_back({replaced[r + 1], model.template_mesh().C, std::nullopt, "+ " + names[r]});
      grid[1].push_back({replaced[r + 1], Colours(), distance_field(replaced[r + 1], replaced[r], scale, largest, p.unit.name), ""});
    }
    render_grid_png(framing, grid, out.folder() / "replacement.png", g);
    out.add_figure("replacement.png");
  }
  s.header = out.header();
  out.commit(s);
  return {s, out.destination()};
}

LatentPairResult run_latent_swap(const LatentPairOptions& o) {
  SubjectPair p = load_pair(o, DefaultPair::FirstTwo);
  StudyOutput out(o.out, o.force, StudyKind::Swap, o.command_line);
  LatentPairSummary s = start_summary(out, o, p);
  const TrainedModel& model = *p.model;
  const double scale = p.unit.mm_per_unit;
  const int kappa = model.kappa();
  const auto& names = model.region_names();
  Eigen::MatrixXd swapped(static_cast<Eigen::Index>(names.size()), p.z_from.size());
  for (size_t r = 0; r < names.size(); ++r) {
    swapped.row(static_cast<Eigen::Index>(r)) = p.z_from;
    swapped.row(static_cast<Eigen::Index>(r)).segment(static_cast<Eigen::Index>(r) * kappa, kappa) =
        p.z_to.segment(static_cast<Eigen::Index>(r) * kappa, kappa);
  }
  const std::vector<Vertices> meshes = model.generate(swapped);
  for (size_t r = 0; r < names.size(); ++r) {
    s.regions.push_back(measure_step(model, r, p.g_from, meshes[r], p.g_to, scale));
    write_mesh(model, meshes[r], out.folder() / "swap" / (names[r] + ".ply"));
  }
  finish_regions(out, s);
  if (out.figures_possible()) {
    GridOptions g = grid_options(o, "each region of " + p.from + " swapped for " + p.to + "'s");
    g.column_labels = {"swapped", "to " + p.from + " (source)", "to " + p.to + " (target)"};
    const double largest = (p.g_to - p.g_from).rowwise().norm().maxCoeff() * scale;
    std::vector<std::vector<GridCell>> grid;
    for (size_t r = 0; r < names.size(); ++r) {
      g.row_labels.push_back(names[r]);
      grid.push_back({{meshes[r], model.template_mesh().C, std::nullopt, ""},
                      {meshes[r], Colours(), distance_field(meshes[r], p.g_from, scale, largest, p.unit.name), ""},
                      {meshes[r], Colours(), distance_field(meshes[r], p.g_to, scale, largest, p.unit.name), ""}});
    }
    render_grid_png(framing_of(model, p.g_from), grid, out.folder() / "swap.png", g);
    out.add_figure("swap.png");
  }
  s.header = out.header();
  out.commit(s);
  return {s, out.destination()};
}

}  // namespace ledvae
