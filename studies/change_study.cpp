#include "studies/change_study.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>

#include "analysis/core/errors.h"
#include "analysis/core/parallel.h"
#include "analysis/geometry/normals.h"
#include "analysis/io/csv.h"
#include "analysis/shape/model_directory.h"
#include "analysis/stats/mahalanobis.h"
#include "analysis/stats/retest_noise.h"
#include "encoder/trained_model.h"
#include "studies/effect_maps.h"
#include "studies/json_fields.h"
#include "studies/study_data.h"
#include "studies/study_scan.h"
#include "viz/render.h"
#include "workflows/encode.h"
#include "workflows/loaded_model.h"
#include "workflows/region_reliability.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

template <class F> void fields(ChangeRegion& r, const F& f) {
  f("region", r.region), f("retest_n", r.retest_n), f("note", r.note), f("t2", r.t2), f("percentile", r.percentile), f("p", r.p), f("holm_p", r.holm_p), f("changed", r.changed),
      f("p_normal", r.p_normal), f("p_heavy_tailed", r.p_heavy_tailed), f("noise_tail", r.noise_tail),
      f("registration", r.registration), f("displacement_median", r.displacement_median), f("displacement_max", r.displacement_max);
}

template <class F> void fields(ChangeSummary& s, const F& f) {
  f("model", s.model), f("before", s.before), f("after", s.after), f("retest_first", s.retest_first), f("retest_second", s.retest_second),
      f("retest_n", s.retest_n), f("unit", s.unit), f("mm_per_unit", s.mm_per_unit), f("max_displacement", s.max_displacement),
      f("rigid_rms", s.rigid_rms), f("regions", s.regions), f("changed_holm_0.05", s.changed), f("unreliable_registration", s.unreliable_registration);
}

}  // namespace

LEDVAE_JSON_FROM_FIELDS(ChangeRegion)

void to_json(nlohmann::json& j, const ChangeSummary& s) {
  j = s.header;
  fields(for_writing(s), JsonWriter{j});
  j["multiplicity"] = "holm across regions, familywise 5 %";
  j["noise"] = "test-retest: the larger p of Hotelling T^2 of the code change against the covariance of no-change differences (exact F) "
               "and a multivariate t fit of those differences calibrated by a parametric bootstrap";
}

void from_json(const nlohmann::json& j, ChangeSummary& s) {
  s = ChangeSummary();
  s.header = j.get<StudyHeader>();
  fields(s, JsonReader{j});
}

namespace {

void check_options(const ChangeOptions& o) {
  if (o.before.empty() || o.after.empty()) throw UsageError("give both scans: --before and --after");
  if (o.retest_first.empty() || o.retest_second.empty())
    throw UsageError("the scan noise is measured, not assumed: give the test-retest cohort's codes as --retest-first and --retest-second");
  if (o.retest_first_regions.empty() != o.retest_second_regions.empty())
    throw UsageError("give the test-retest registrations' reliability for both scans: --retest-first-regions and --retest-second-regions");
  if (o.mm_per_unit && !(*o.mm_per_unit > 0)) throw UsageError("--mm-per-unit must be positive");
  if (o.bootstrap < 0) throw UsageError("--bootstrap must be 0 (the normal test alone) or a number of draws");
  if (o.bootstrap > 0 && o.bootstrap < 400)
    throw UsageError("--bootstrap " + std::to_string(o.bootstrap) + " cannot reach the p-values Holm needs across the regions; give at least 400 (default 2000)");
  if (o.registration && o.align) throw UsageError("--register brings the scans into the model's frame itself; drop --align");
  if (o.registration && !(o.before_regions.empty() && o.after_regions.empty()))
    throw UsageError("--before-regions and --after-regions are for scans registered earlier; with --register the study measures the registration itself");
}

// The test-retest cohort's code differences (second - first), one row per subject in both files.
struct RetestDifferences {
  std::vector<std::string> ids;
  Eigen::MatrixXd differences;
  std::optional<CodeKind> kind;
};

RetestDifferences retest_differences(const ChangeOptions& o, const TrainedModel& model) {
  const NumericTable first = read_numeric_table(o.retest_first, {}, true), second = read_numeric_table(o.retest_second, {}, true);
  if (first.code_kind != second.code_kind)
    throw InputError(o.retest_second.string() + ": its codes are of another kind than " + o.retest_first.string() + "'s (code_kind)");
  const std::vector<int> first_cols = model_latent_columns(model, first), second_cols = model_latent_columns(model, second);
  std::map<std::string, Eigen::Index> second_rows;
  for (size_t i = 0; i < second.ids.size(); ++i)
    if (!second_rows.emplace(second.ids[i], static_cast<Eigen::Index>(i)).second)
      throw InputError(o.retest_second.string() + ": subject '" + second.ids[i] + "' has two rows");
  std::set<std::string> seen;
  for (const std::string& id : first.ids) {
    if (!seen.insert(id).second) throw InputError(o.retest_first.string() + ": subject '" + id + "' has two rows");
    if (!second_rows.count(id))
      throw InputError(o.retest_second.string() + ": no row for subject '" + id + "' of " + o.retest_first.string() +
                       " (every test-retest subject needs both scans)");
  }
  if (second.ids.size() != first.ids.size())
    for (const std::string& id : second.ids)
      if (!seen.count(id))
        throw InputError(o.retest_first.string() + ": no row for subject '" + id + "' of " + o.retest_second.string() +
                         " (every test-retest subject needs both scans)");
  RetestDifferences r{first.ids, Eigen::MatrixXd(static_cast<Eigen::Index>(first.ids.size()), static_cast<Eigen::Index>(first_cols.size())), first.code_kind};
  for (size_t i = 0; i < first.ids.size(); ++i) {
    const Eigen::Index j = second_rows.at(first.ids[i]);
    for (size_t k = 0; k < first_cols.size(); ++k)
      r.differences(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) =
          second.values(j, second_cols[k]) - first.values(static_cast<Eigen::Index>(i), first_cols[k]);
  }
  return r;
}

// Per region of the model, the test-retest rows whose two registrations are both reliable there (every row
// without the reliability tables).
std::vector<std::vector<Eigen::Index>> reliable_retest_rows(const ChangeOptions& o, const TrainedModel& model, const std::vector<std::string>& ids) {
  const size_t regions = model.region_names().size();
  std::vector<std::vector<Eigen::Index>> rows(regions);
  if (o.retest_first_regions.empty()) {
    for (auto& r : rows)
      for (size_t i = 0; i < ids.size(); ++i) r.push_back(static_cast<Eigen::Index>(i));
    return rows;
  }
  const RegionReliabilityTable first = read_region_reliability(o.retest_first_regions), second = read_region_reliability(o.retest_second_regions);
  const auto lookup = [&](const RegionReliabilityTable& table, const fs::path& file, const std::string& id, const std::string& region) {
    const auto subject = table.find(id);
    if (subject == table.end()) throw InputError(file.string() + ": no rows for test-retest subject '" + id + "'");
    const auto it = subject->second.find(region);
    if (it == subject->second.end()) throw InputError(file.string() + ": no row for test-retest subject '" + id + "' in region '" + region + "'");
    return it->second;
  };
  for (size_t r = 0; r < regions; ++r)
    for (size_t i = 0; i < ids.size(); ++i) {
      const std::string& region = model.region_names()[r];
      if (lookup(first, o.retest_first_regions, ids[i], region) && lookup(second, o.retest_second_regions, ids[i], region))
        rows[r].push_back(static_cast<Eigen::Index>(i));
    }
  return rows;
}

std::string registration_mark(const ScanReliability& a, const ScanReliability& b, const std::string& region) {
  const auto ia = a.find(region), ib = b.find(region);
  if (ia == a.end() && ib == b.end()) return "";
  const bool unreliable = (ia != a.end() && !ia->second) || (ib != b.end() && !ib->second);
  return unreliable ? "unreliable" : "reliable";
}

// Per region: the code change against the test-retest noise, Holm across the regions; per latent its change.
std::vector<ChangeRegion> region_changes(const TrainedModel& model, const Eigen::MatrixXd& noise, const std::vector<std::vector<Eigen::Index>>& noise_rows,
                                         const Eigen::RowVectorXd& before, const Eigen::RowVectorXd& after, const std::string& retest_file,
                                         const RetestNoiseOptions& noise_options, std::vector<ChangeLatent>& latents) {
  const int kappa = model.kappa();
  std::vector<ChangeRegion> regions;
  Eigen::VectorXd p = Eigen::VectorXd::Ones(static_cast<Eigen::Index>(model.region_names().size()));
  for (size_t r = 0; r < model.region_names().size(); ++r) {
    const Eigen::Index start = static_cast<Eigen::Index>(r) * kappa;
    const std::string& name = model.region_names()[r];
    ChangeRegion x;
    x.region = name;
    x.retest_n = noise_rows[r].size();
    const Eigen::VectorXd d = (after - before).segment(start, kappa).transpose();
    if (static_cast<int>(x.retest_n) < kappa + 1) {
      x.note = "not tested: " + std::to_string(x.retest_n) + " test-retest subjects registered reliably here; " + std::to_string(kappa + 1) +
               " needed to measure the noise";
      x.t2 = x.percentile = x.p_normal = x.p_heavy_tailed = std::nan("");
      regions.push_back(x);
      for (int k = 0; k < kappa; ++k)
        latents.push_back({name, name + "_" + std::to_string(k + 1), before[start + k], after[start + k], d[k], std::nan(""), std::nan(""), std::nan("")});
      continue;
    }
    std::optional<RetestNoise> region_noise;
    try {
      region_noise.emplace(noise(noise_rows[r], Eigen::seqN(start, kappa)), noise_options);
    } catch (const InputError& e) {
      throw InputError(retest_file + ", region '" + name + "': " + e.what());
    }
    const RetestNoise::Change c = region_noise->change(d);
    x.t2 = c.t2;
    x.percentile = c.percentile;
    x.p = p[static_cast<Eigen::Index>(r)] = c.p_value;
    x.p_normal = c.p_gaussian;
    x.p_heavy_tailed = c.p_heavy_tailed;
    const double nu = region_noise->tail_nu();
    x.noise_tail = std::isinf(nu) ? "normal" : "t, " + format_number(nu) + " df";
    regions.push_back(x);
    for (int k = 0; k < kappa; ++k)
      latents.push_back({name, name + "_" + std::to_string(k + 1), before[start + k], after[start + k], d[k], region_noise->sd()[k], c.z[k],
                         c.half_width_95[k]});
  }
  // Holm across the regions tested; an untested one is no member of the family.
  std::vector<size_t> tested;
  for (size_t r = 0; r < regions.size(); ++r)
    if (regions[r].note.empty()) tested.push_back(r);
  Eigen::VectorXd tested_p(static_cast<Eigen::Index>(tested.size()));
  for (size_t i = 0; i < tested.size(); ++i) tested_p[static_cast<Eigen::Index>(i)] = p[static_cast<Eigen::Index>(tested[i])];
  const RegionFlags flags = flag_deviating_regions(tested_p);
  for (size_t i = 0; i < tested.size(); ++i) {
    regions[tested[i]].holm_p = flags.holm_p[static_cast<Eigen::Index>(i)];
    regions[tested[i]].changed = flags.deviates[i];
  }
  return regions;
}

struct ChangeField {
  Mesh shape;                   // the earlier mesh
  Eigen::VectorXd normal, length;  // per vertex, in the summary's unit
  double rigid_rms = 0;
};

// The later mesh rigidly fitted onto the earlier over the vertices of regions both registrations vouch
// for (all vertices when none is known), and the change per vertex.
ChangeField change_field(const TrainedModel& model, const Vertices& before, const Vertices& after, const std::vector<ChangeRegion>& regions,
                         double mm_per_unit) {
  const Eigen::Index n = before.rows();
  Eigen::VectorXd weights = Eigen::VectorXd::Ones(n);
  bool any_unreliable = false;
  for (const ChangeRegion& r : regions) any_unreliable = any_unreliable || r.registration == "unreliable";
  if (any_unreliable) {
    weights.setZero();
    for (size_t r = 0; r < regions.size(); ++r)
      if (regions[r].registration != "unreliable")
        for (int v : model.region_vertices()[r]) weights[v] = 1;
    if (weights.sum() < 3) weights.setOnes();
  }
  const Alignment fit = weighted_procrustes(after, before, weights, false);
  const Vertices moved = apply_alignment(fit, after);
  ChangeField f;
  f.shape = Mesh{before, model.template_mesh().F, {}};
  f.normal = normal_displacement(before, moved, vertex_normals(before, model.template_mesh().F)) * mm_per_unit;
  f.length = (moved - before).rowwise().norm() * mm_per_unit;
  f.rigid_rms = fit.rms_after * mm_per_unit;
  return f;
}

void region_displacements(const TrainedModel& model, const ChangeField& f, std::vector<ChangeRegion>& regions) {
  for (size_t r = 0; r < regions.size(); ++r) {
    std::vector<double> lengths;
    for (int v : model.region_vertices()[r]) lengths.push_back(f.length[v]);
    if (lengths.empty()) continue;
    std::nth_element(lengths.begin(), lengths.begin() + static_cast<long>(lengths.size() / 2), lengths.end());
    regions[r].displacement_median = lengths[lengths.size() / 2];
    regions[r].displacement_max = *std::max_element(lengths.begin(), lengths.end());
  }
}

void write_tables(const StudyOutput& out, const std::vector<ChangeRegion>& regions, const std::vector<ChangeLatent>& latents, int kappa) {
  std::vector<std::vector<std::string>> region_rows, latent_rows;
  for (const ChangeRegion& r : regions)
    region_rows.push_back({r.region, std::to_string(kappa), std::to_string(r.retest_n), format_number(r.t2), format_number(r.percentile),
                           format_number(r.p), format_number(r.holm_p), r.changed ? "yes" : "no", r.registration,
                           format_number(r.displacement_median), format_number(r.displacement_max), format_number(r.p_normal),
                           format_number(r.p_heavy_tailed), r.noise_tail, r.note});
  for (const ChangeLatent& l : latents)
    latent_rows.push_back({l.region, l.latent, format_number(l.before), format_number(l.after), format_number(l.change),
                           format_number(l.noise_sd), format_number(l.z), format_number(l.half_width_95)});
  out.write_csv("results.csv", {"region", "latents", "retest_n", "t2", "percentile", "p", "holm_p", "changed_holm_0.05", "registration",
                                "displacement_median", "displacement_max", "p_normal", "p_heavy_tailed", "noise_tail", "note"},
                region_rows);
  out.write_csv("latents.csv", {"latent_region", "latent", "before", "after", "change", "noise_sd", "z", "no_change_half_width_95"}, latent_rows);
}

void render_change(StudyOutput& out, const ChangeField& f, const DistanceUnit& unit) {
  if (!out.figures_possible()) return;
  RenderOptions r;
  r.width = 640;
  r.height = 560;
  r.field = ScalarField{f.normal, ColourMap::Diverging, 0.0, unit.titled("change along the normal, after - before")};
  render_mesh_png(f.shape, out.folder() / "change.png", r);
  out.add_figure("change.png");
}

}  // namespace

ChangeResult run_change(const ChangeOptions& options) {
  check_options(options);
  StudyOutput out(options.out, options.force, StudyKind::Change, options.command_line);
  const LoadedModel loaded(options.model_dir, options.device, options.threads);
  const AlignMode align = options.registration ? AlignMode::None : resolve_alignment(options.align, loaded.manifest());
  const std::shared_ptr<const TrainedModel> model = loaded.network();
  const RetestDifferences retest = retest_differences(options, *model);
  // The scans are encoded into the kind of codes the test-retest cohort holds (older files: mu).
  const CodeKind kind = retest.kind.value_or(CodeKind::Mu);
  out.set_code_kind(kind);
  const ShapeCoder& coder = loaded.coder(kind);
  StudyScanRequest request{options.before, options.subject.empty() ? options.before.stem().string() : options.subject, options.registration,
                           options.before_regions, options.mm_per_unit, align, options.registration ? "before_" : ""};
  const StudyScan before = read_study_scan(out, request, loaded, coder);
  request.file = options.after;
  request.subject = options.subject.empty() ? options.after.stem().string() : options.subject;
  request.registration_regions = options.after_regions;
  request.prefix = options.registration ? "after_" : "";
  const StudyScan after = read_study_scan(out, request, loaded, coder);
  const Eigen::MatrixXd codes = coder.encode({before.scan.mesh.V, after.scan.mesh.V});

  ChangeResult result;
  std::vector<ChangeRegion> regions = region_changes(*model, retest.differences, reliable_retest_rows(options, *model, retest.ids), codes.row(0),
                                                     codes.row(1), options.retest_first.string(),
                                                     RetestNoiseOptions{options.bootstrap, options.seed, resolve_threads(options.threads)}, result.latents);
  for (ChangeRegion& r : regions) {
    r.registration = registration_mark(before.reliability, after.reliability, r.region);
    if (r.registration == "unreliable") r.changed = false;
  }
  const DistanceUnit unit = distance_unit(options.mm_per_unit, loaded.manifest(), options.model_dir.string());
  const ChangeField field = change_field(*model, before.scan.mesh.V, after.scan.mesh.V, regions, unit.mm_per_unit);
  region_displacements(*model, field, regions);
  write_tables(out, regions, result.latents, model->kappa());
  write_displacement_files(out.folder() / "displacement", field.shape, vertex_regions(*model),
                           {{"change_along_normal", field.normal}, {"change_length", field.length}});
  render_change(out, field, unit);

  ChangeSummary& s = result.summary;
  s.header = out.header();
  s.model = fs::absolute(options.model_dir).lexically_normal().string();
  s.before = options.before.string();
  s.after = options.after.string();
  s.retest_first = options.retest_first.string();
  s.retest_second = options.retest_second.string();
  s.retest_n = static_cast<std::size_t>(retest.differences.rows());
  s.unit = unit.name;
  s.mm_per_unit = unit.mm_per_unit;
  s.max_displacement = field.length.maxCoeff();
  s.rigid_rms = field.rigid_rms;
  s.regions = regions;
  for (const ChangeRegion& r : regions) {
    if (r.changed) s.changed.push_back(r.region);
    if (r.registration == "unreliable") s.unreliable_registration.push_back(r.region);
  }
  out.commit(s);
  result.folder = out.destination();
  return result;
}

}  // namespace ledvae
