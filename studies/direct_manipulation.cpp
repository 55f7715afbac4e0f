#include "studies/direct_manipulation.h"

#include <cmath>
#include <map>

#include "analysis/core/errors.h"
#include "analysis/io/codes.h"
#include "analysis/io/csv.h"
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

template <class F> void fields(ManipulationSummary& s, const F& f) {
  f("model", s.model), f("start", s.start), f("unit", s.unit), f("mm_per_unit", s.mm_per_unit), f("iterations", s.iterations),
      f("learning_rate", s.learning_rate), f("regions", s.regions), f("vertices", s.vertices),
      f("mean_distance_before", s.mean_distance_before), f("mean_distance_after", s.mean_distance_after),
      f("max_distance_after", s.max_distance_after), f("mean_displacement_inside", s.mean_displacement_inside),
      f("mean_displacement_outside", s.mean_displacement_outside), f("mean_displacement_border", s.mean_displacement_border),
      f("outside_to_inside", s.outside_to_inside);
}

}  // namespace

void to_json(nlohmann::json& j, const ManipulationSummary& s) {
  j = s.header;
  fields(for_writing(s), JsonWriter{j});
}
void from_json(const nlohmann::json& j, ManipulationSummary& s) {
  j.get_to(s.header);
  fields(s, JsonReader{j});
}

namespace {

struct Target {
  int vertex = 0;
  size_t region = 0;
  Eigen::RowVector3d position = Eigen::RowVector3d::Zero();
};

void check_options(const ManipulationOptions& o) {
  if (o.iterations < 1) throw UsageError("--iterations must be at least 1");
  if (!(o.learning_rate > 0)) throw UsageError("--lr must be positive");
  if (o.figure_size < 64 || o.figure_size > 2000) throw UsageError("--figure-size must lie in 64..2000");
  if (o.codes.empty() != o.subject.empty()) throw UsageError("--codes and --subject go together");
}

std::vector<Target> read_targets(const fs::path& file, const TrainedModel& model, const Vertices& start, double mm_per_unit) {
  const CsvTable t = read_csv(file);
  const int vertex = t.column("vertex");
  const bool offsets = t.find_column("dx") >= 0;
  const int cx = t.column(offsets ? "dx" : "x"), cy = t.column(offsets ? "dy" : "y"), cz = t.column(offsets ? "dz" : "z");
  const std::vector<int> owner = owning_regions(model.region_vertices(), model.template_mesh().vertex_count());
  std::vector<Target> out;
  std::map<int, long> seen;
  for (size_t row = 0; row < t.rows.size(); ++row) {
    const std::string where = file.string() + ":" + std::to_string(t.line_numbers[row]);
    const double v = t.number(row, vertex);
    if (!(v >= 0 && v < static_cast<double>(owner.size()) && v == std::floor(v)))
      throw InputError(where + ": vertex " + t.rows[row][static_cast<size_t>(vertex)] + " is not a vertex index of the template (0.." +
                       std::to_string(owner.size() - 1) + ")");
    Target target;
    target.vertex = static_cast<int>(v);
    if (owner[static_cast<size_t>(target.vertex)] < 0)
      throw InputError(where + ": vertex " + std::to_string(target.vertex) + " belongs to no region (a contour vertex of a model prepared without --include-contours?)");
    if (!seen.emplace(target.vertex, t.line_numbers[row]).second)
      throw InputError(where + ": vertex " + std::to_string(target.vertex) + " is listed twice (first on line " + std::to_string(seen[target.vertex]) + ")");
    target.region = static_cast<size_t>(owner[static_cast<size_t>(target.vertex)]);
    const Eigen::RowVector3d value(t.number(row, cx), t.number(row, cy), t.number(row, cz));
    if (!value.allFinite()) throw InputError(where + ": the target is not finite");
    target.position = offsets ? Eigen::RowVector3d(start.row(target.vertex) + value / mm_per_unit) : value;
    out.push_back(target);
  }
  if (out.empty()) throw InputError(file.string() + ": no targets");
  return out;
}

Eigen::RowVectorXd start_code(const ManipulationOptions& o, const TrainedModel& model, const ModelDirectory& dir) {
  if (!o.codes.empty()) {
    const Codes codes = read_codes_csv(o.codes, model.region_names(), model.kappa());
    for (size_t i = 0; i < codes.subjects.size(); ++i)
      if (codes.subjects[i] == o.subject) return codes.mu.row(static_cast<Eigen::Index>(i));
    throw UsageError("--subject " + o.subject + " is not in " + o.codes.string());
  }
  const CoordinateCache cache(dir.coordinates_file());
  std::vector<Vertices> train;
  for (long long row : dir.split("train").cache_rows) train.push_back(cache.subject(row));
  return model.encode(train).colwise().mean();
}

double distance_to_targets(const Vertices& mesh, const std::vector<Target>& targets, double* largest) {
  double sum = 0;
  *largest = 0;
  for (const Target& t : targets) {
    const double d = (mesh.row(t.vertex) - t.position).norm();
    sum += d;
    *largest = std::max(*largest, d);
  }
  return sum / static_cast<double>(targets.size());
}

}  // namespace

ManipulationResult run_manipulation(const ManipulationOptions& o) {
  check_options(o);
  const ModelDirectory dir(o.model_dir);
  const auto model = TrainedModel::load(dir.root(), o.device, o.threads);
  const DistanceUnit unit = distance_unit(o.mm_per_unit, dir.read_manifest(), o.model_dir.string());
  const Eigen::RowVectorXd z0 = start_code(o, *model, dir);
  const Vertices initial = model->generate(z0).front();
  const std::vector<Target> targets = read_targets(o.targets, *model, initial, unit.mm_per_unit);
  StudyOutput out(o.out, o.force, StudyKind::Manipulate, o.command_line);

  ManipulationSummary s;
  s.model = fs::absolute(o.model_dir).lexically_normal().string();
  s.start = o.subject.empty() ? "mean training code" : o.subject;
  s.unit = unit.name;
  s.mm_per_unit = unit.mm_per_unit;
  s.iterations = o.iterations;
  s.learning_rate = o.learning_rate;
  s.vertices = static_cast<int>(targets.size());

  // One optimisation per touched region, in model order, each on that region's vertices and codes.
  Eigen::RowVectorXd z = z0;
  const int kappa = model->kappa();
  std::vector<bool> edited(model->region_names().size(), false);
  for (size_t r = 0; r < model->region_names().size(); ++r) {
    std::vector<int> vertices;
    Vertices goal(0, 3);
    for (const Target& t : targets)
      if (t.region == r) {
        vertices.push_back(t.vertex);
        goal.conservativeResize(goal.rows() + 1, 3);
        goal.row(goal.rows() - 1) = t.position;
      }
    if (vertices.empty()) continue;
    std::vector<int> latents;
    for (int k = 0; k < kappa; ++k) latents.push_back(static_cast<int>(r) * kappa + k);
    z = model->fit_vertices(z, vertices, goal, latents, o.iterations, o.learning_rate);
    s.regions.push_back(model->region_names()[r]);
    edited[r] = true;
  }
  const Vertices result = model->generate(z).front();

  double largest_before = 0, largest_after = 0;
  s.mean_distance_before = distance_to_targets(initial, targets, &largest_before) * unit.mm_per_unit;
  s.mean_distance_after = distance_to_targets(result, targets, &largest_after) * unit.mm_per_unit;
  s.max_distance_after = largest_after * unit.mm_per_unit;
  const Eigen::VectorXd moved = (result - initial).rowwise().norm() * unit.mm_per_unit;
  // Inside: the edited regions' vertices; outside: the other regions'; border: vertices of no region
  // (contours of a model prepared without them), which join the regions and move with either side.
  enum Place { Border, Inside, Outside };
  std::vector<Place> place(static_cast<size_t>(moved.size()), Border);
  for (size_t r = 0; r < edited.size(); ++r)
    for (int v : model->region_vertices()[r])
      if (place[static_cast<size_t>(v)] != Inside) place[static_cast<size_t>(v)] = edited[r] ? Inside : Outside;
  double sum[3] = {0, 0, 0};
  long count[3] = {0, 0, 0};
  for (Eigen::Index v = 0; v < moved.size(); ++v) sum[place[static_cast<size_t>(v)]] += moved[v], ++count[place[static_cast<size_t>(v)]];
  auto mean_of = [&](Place p) { return count[p] ? sum[p] / static_cast<double>(count[p]) : 0.0; };
  s.mean_displacement_inside = mean_of(Inside);
  s.mean_displacement_outside = mean_of(Outside);
  s.mean_displacement_border = mean_of(Border);
  s.outside_to_inside = s.mean_displacement_inside > 0 ? s.mean_displacement_outside / s.mean_displacement_inside : 0.0;

  Mesh mesh = model->template_mesh();
  mesh.V = initial;
  write_ply(out.folder() / "initial.ply", mesh);
  mesh.V = result;
  write_ply(out.folder() / "edited.ply", mesh);
  Mesh markers;
  markers.V.resize(static_cast<Eigen::Index>(targets.size()), 3);
  markers.F.resize(0, 3);
  std::vector<std::vector<std::string>> rows;
  for (size_t k = 0; k < targets.size(); ++k) {
    const Target& t = targets[k];
    markers.V.row(static_cast<Eigen::Index>(k)) = t.position;
    rows.push_back({std::to_string(t.vertex), model->region_names()[t.region], format_number(t.position[0]), format_number(t.position[1]),
                    format_number(t.position[2]), format_number((initial.row(t.vertex) - t.position).norm() * unit.mm_per_unit),
                    format_number((result.row(t.vertex) - t.position).norm() * unit.mm_per_unit)});
  }
  write_ply(out.folder() / "markers.ply", markers);
  out.write_csv("vertices.csv", {"vertex", "region", "target_x", "target_y", "target_z", "distance_before", "distance_after"}, rows);
  if (out.figures_possible()) {
    GridOptions g;
    g.cell_width = g.cell_height = o.figure_size;
    g.title = "direct manipulation of " + std::to_string(targets.size()) + " vertices";
    g.column_labels = {"initial", "edited", "moved (" + unit.name + ")"};
    Mesh framing = model->template_mesh();
    framing.V = initial;
    const std::vector<std::vector<GridCell>> cells = {{{initial, model->template_mesh().C, std::nullopt, ""},
                                                       {result, model->template_mesh().C, std::nullopt, ""},
                                                       {result, Colours(), ScalarField{moved, ColourMap::Sequential, 0.0, unit.name}, ""}}};
    render_grid_png(framing, cells, out.folder() / "manipulation.png", g);
    out.add_figure("manipulation.png");
  }
  s.header = out.header();
  out.commit(s);
  return {s, out.destination()};
}

}  // namespace ledvae
