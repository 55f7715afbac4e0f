#include "studies/profile_study.h"

#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <functional>
#include <map>
#include <memory>

#include "analysis/core/errors.h"
#include "analysis/geometry/alignment.h"
#include "analysis/geometry/normals.h"
#include "analysis/io/csv.h"
#include "analysis/io/mesh_io.h"
#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/model_directory.h"
#include "analysis/stats/mahalanobis.h"
#include "encoder/trained_model.h"
#include "studies/effect_maps.h"
#include "studies/json_fields.h"
#include "studies/normative_study.h"
#include "studies/study_data.h"
#include "studies/study_scan.h"
#include "workflows/encode.h"
#include "workflows/loaded_model.h"
#include "workflows/register.h"
#include "workflows/scan_screening.h"
#include "viz/render.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

template <class F> void fields(ProfileRegion& r, const F& f) {
  f("region", r.region), f("mahalanobis", r.mahalanobis), f("percentile", r.percentile), f("p", r.p), f("holm_p", r.holm_p),
      f("deviates", r.deviates), f("flag", r.flag), f("chi2_percentile", r.chi2_percentile);
}

template <class F> void fields(ProfileAlignment& a, const F& f) {
  f("mode", a.mode), f("rms_before", a.rms_before), f("rms_after", a.rms_after);
}

// The keys every profile has; unit, mm_per_unit, max_abs_displacement and unreliable_registration came later.
template <class F> void fields(ProfileSummary& s, const F& f) {
  f("model", s.model), f("subject", s.subject), f("scan", s.scan), f("reference", s.reference), f("reference_n", s.reference_n),
      f("match", s.match), f("alignment", s.alignment), f("regions", s.regions), f("above_95th", s.above_95th),
      f("above_99th", s.above_99th), f("deviating_holm_0.05", s.deviating), f("omnibus", s.omnibus), f("screening", s.screening);
}

}  // namespace

void to_json(nlohmann::json& j, const ProfileRegion& r) {
  fields(for_writing(r), JsonWriter{j});
  j["registration"] = r.registration;
}

void from_json(const nlohmann::json& j, ProfileRegion& r) {
  fields(r, JsonReader{j});
  r.registration = j.value("registration", "");
}

void to_json(nlohmann::json& j, const ProfileOmnibus& o) {
  j = {{"latents", o.latents}, {"note", o.note}};
  for (const auto& [key, value] : {std::pair<const char*, double>{"mahalanobis", o.mahalanobis}, {"percentile", o.percentile}, {"p", o.p},
                                   {"chi2_percentile", o.chi2_percentile}})
    j[key] = o.computed ? nlohmann::json(value) : nlohmann::json();
}

void from_json(const nlohmann::json& j, ProfileOmnibus& o) {
  o.latents = j.at("latents").get<int>();
  o.note = j.at("note").get<std::string>();
  o.computed = !j.at("p").is_null();
  if (!o.computed) return;
  o.mahalanobis = j.at("mahalanobis").get<double>();
  o.percentile = j.at("percentile").get<double>();
  o.p = j.at("p").get<double>();
  o.chi2_percentile = j.at("chi2_percentile").get<double>();
}

LEDVAE_JSON_FROM_FIELDS(ProfileAlignment)

void to_json(nlohmann::json& j, const ProfileSummary& s) {
  j = s.header;
  fields(for_writing(s), JsonWriter{j});
  j["unit"] = s.unit;
  j["mm_per_unit"] = s.mm_per_unit;
  j["max_abs_displacement"] = s.max_abs_displacement;
  j["unreliable_registration"] = s.unreliable_registration;
  j["multiplicity"] = "holm across regions, familywise 5 %";
  j["normative"] = s.normative;
  j["age"] = s.age ? nlohmann::json(*s.age) : nlohmann::json();
  j["registration_fit"] = s.registration_fit ? nlohmann::json(*s.registration_fit) : nlohmann::json();
}

void from_json(const nlohmann::json& j, ProfileSummary& s) {
  s = ProfileSummary();
  s.header = j.get<StudyHeader>();
  fields(s, JsonReader{j});
  s.unit = j.value("unit", "units");
  s.mm_per_unit = j.value("mm_per_unit", 1.0);
  s.max_abs_displacement = j.value("max_abs_displacement", 0.0);
  s.unreliable_registration = j.value("unreliable_registration", std::vector<std::string>());
  s.normative = j.value("normative", "");
  if (j.contains("age") && !j.at("age").is_null()) s.age = j.at("age").get<double>();
  if (j.contains("registration_fit") && !j.at("registration_fit").is_null()) s.registration_fit = j.at("registration_fit").get<RegistrationFit>();
}

namespace {

void check_options(const ProfileOptions& o) {
  if (o.mm_per_unit && !(*o.mm_per_unit > 0)) throw UsageError("--mm-per-unit must be positive");
  for (const MatchRule& r : o.match)
    if (r.column.empty()) throw UsageError("--match '=" + r.value + "': expected column or column=value");
  if (!o.match.empty() && o.reference_subjects.empty()) throw UsageError("--match needs --reference-subjects");
  if (o.normative.empty() == o.reference.empty()) throw UsageError("give the reference as --reference codes.csv or as --normative normative.json (one of the two)");
  if (!o.normative.empty() && !o.match.empty()) throw UsageError("--match restricts a --reference; a --normative model takes the subject's --age and --covariate values instead");
  if (!o.normative.empty() && !o.age) throw UsageError("--normative needs the subject's --age");
  if (o.normative.empty() && (o.age || !o.covariates.empty())) throw UsageError("--age and --covariate are for a --normative model");
  if (o.registration && o.align) throw UsageError("--register brings the scan into the model's frame itself; drop --align");
  if (o.registration && !o.registration_regions.empty())
    throw UsageError("--registration-regions is for a scan registered earlier; with --register the study measures the registration itself");
}

// An unreliable region is marked and never called deviating.
void mark_registration(std::vector<ProfileRegionResult>& regions, const ScanReliability& reliability) {
  for (ProfileRegionResult& r : regions) {
    const auto it = reliability.find(r.region);
    if (it == reliability.end()) continue;
    r.registration = it->second ? "reliable" : "unreliable";
    if (!it->second) r.deviates = false;
  }
}

// Gives every bare rule the subject's own value in `subjects`; returns each rule's column there.
std::vector<int> resolve_match(std::vector<MatchRule>& rules, const CsvTable& subjects, const std::string& subject_id) {
  std::vector<int> cols;
  for (MatchRule& r : rules) {
    cols.push_back(subjects.column(r.column));
    if (!r.value.empty()) continue;
    const auto id_col = static_cast<size_t>(subjects.column("subject"));
    for (size_t row = 0; row < subjects.rows.size() && r.value.empty(); ++row)
      if (subjects.rows[row][id_col] == subject_id) r.value = subjects.rows[row][static_cast<size_t>(cols.back())];
    if (r.value.empty())
      throw InputError(subjects.file + ": --match " + r.column + " takes the value of subject '" + subject_id +
                       "', which has no row (or an empty cell) there; give --subject or column=value");
  }
  return cols;
}

std::string match_text(const std::vector<MatchRule>& rules) {
  std::string text;
  for (const MatchRule& r : rules) text += (text.empty() ? "" : ",") + r.column + "=" + r.value;
  return text;
}

struct ReferenceSelection {
  std::vector<size_t> members;  // rows of the reference codes table
  std::string match;            // the applied rules; empty without rules
};

// The reference rows that satisfy every rule, less the explicitly named subject.
ReferenceSelection select_reference(const ProfileOptions& o, const NumericTable& reference, const std::string& subject_id) {
  ReferenceSelection s;
  std::vector<MatchRule> rules = o.match;
  CsvTable subjects;
  std::vector<size_t> rows;
  std::vector<int> cols;
  if (!rules.empty()) {
    subjects = read_csv(o.reference_subjects);
    rows = match_subjects(subjects, reference.ids, reference.file, true);
    cols = resolve_match(rules, subjects, subject_id);
    s.match = match_text(rules);
  }
  for (size_t i = 0; i < reference.ids.size(); ++i) {
    bool keep = reference.ids[i] != o.subject;  // only an explicit subject id leaves the reference
    for (size_t k = 0; k < rules.size() && keep; ++k) keep = subjects.rows[rows[i]][static_cast<size_t>(cols[k])] == rules[k].value;
    if (keep) s.members.push_back(i);
  }
  return s;
}

void require_enough_reference(const ReferenceSelection& s, const std::string& reference_file, int kappa) {
  if (static_cast<int>(s.members.size()) > kappa) return;
  throw InputError(reference_file + ": " + std::to_string(s.members.size()) + " reference subject(s)" +
                   (s.match.empty() ? "" : " match " + s.match) + "; a profile on " + std::to_string(kappa) +
                   " latents per region needs at least " + std::to_string(kappa + 1));
}

Eigen::MatrixXd reference_codes(const NumericTable& reference, const std::vector<size_t>& members, const std::vector<int>& latent_cols) {
  Eigen::MatrixXd codes(static_cast<Eigen::Index>(members.size()), static_cast<Eigen::Index>(latent_cols.size()));
  for (size_t i = 0; i < members.size(); ++i)
    for (size_t k = 0; k < latent_cols.size(); ++k)
      codes(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = reference.values(static_cast<Eigen::Index>(members[i]), latent_cols[k]);
  return codes;
}

CodeKind reference_code_kind(const NumericTable& reference) { return reference.code_kind.value_or(CodeKind::Mu); }

std::string percentile_flag(double percentile) { return percentile > 99 ? "above_99th" : percentile > 95 ? "above_95th" : ""; }

// One region's code against its reference: a cohort's codes, or a normative model at the subject's age.
struct RegionDeviation {
  double d2 = 0, percentile = 0, chi2_percentile = 0, p = 1;
  Eigen::VectorXd mean, sd, z;  // the reference's (or the norm's) mean and sd per latent, the subject's z (t) per latent
};
using RegionDeviationFunction = std::function<RegionDeviation(size_t region, const Eigen::VectorXd& code)>;

RegionDeviationFunction cohort_deviations(const TrainedModel& model, const Eigen::MatrixXd& ref_codes, const std::string& reference_file) {
  auto cohorts = std::make_shared<std::vector<ReferenceCohort>>();
  for (size_t r = 0; r < model.region_names().size(); ++r) {
    try {
      cohorts->emplace_back(ref_codes.middleCols(static_cast<Eigen::Index>(r) * model.kappa(), model.kappa()));
    } catch (const InputError& e) {
      throw InputError(reference_file + ", region '" + model.region_names()[r] + "': " + e.what());
    }
  }
  return [cohorts](size_t region, const Eigen::VectorXd& code) {
    const ReferenceCohort& c = (*cohorts)[region];
    const ReferenceCohort::Deviation d = c.deviation(code);
    return RegionDeviation{d.d2, d.f_percentile, d.chi2_percentile, d.p_value, c.mean(), c.sd(), d.z};
  };
}

double chi2_percentile(double d2, double k) { return 100 * boost::math::cdf(boost::math::chi_squared_distribution<double>(k), d2); }

RegionDeviation from_normative(const NormativeModel& m, double age, const Eigen::RowVectorXd& covariates, const Eigen::VectorXd& code) {
  const NormativeDeviation d = m.deviation(age, covariates, code);
  return RegionDeviation{d.t2, d.f_percentile, chi2_percentile(d.t2, static_cast<double>(code.size())), d.p_value, d.expected,
                         m.band(age, covariates).sd, d.t};
}

// Per region: the code's deviation from its reference, Holm across the regions.
std::vector<ProfileRegionResult> region_deviations(const TrainedModel& model, const Eigen::RowVectorXd& code, const RegionDeviationFunction& deviation) {
  const int kappa = model.kappa();
  std::vector<ProfileRegionResult> regions;
  for (size_t r = 0; r < model.region_names().size(); ++r) {
    ProfileRegionResult x;
    x.region = model.region_names()[r];
    x.code = code.segment(static_cast<Eigen::Index>(r) * kappa, kappa).transpose();
    const RegionDeviation d = deviation(r, x.code);
    x.d2 = d.d2;
    x.mahalanobis = std::sqrt(d.d2);
    x.chi2_percentile = d.chi2_percentile;
    x.percentile = d.percentile;
    x.p = d.p;
    x.flag = percentile_flag(x.percentile);
    x.reference_mean = d.mean;
    x.reference_sd = d.sd;
    x.z = d.z;
    regions.push_back(x);
  }
  Eigen::VectorXd p(static_cast<Eigen::Index>(regions.size()));
  for (size_t r = 0; r < regions.size(); ++r) p[static_cast<Eigen::Index>(r)] = regions[r].p;
  const RegionFlags flags = flag_deviating_regions(p);
  for (size_t r = 0; r < regions.size(); ++r) {
    regions[r].holm_p = flags.holm_p[static_cast<Eigen::Index>(r)];
    regions[r].deviates = flags.deviates[r];
  }
  return regions;
}

// The normative file's regions must be the model's, in order, with its latents.
void check_normative_against_model(const NormativeFile& n, const TrainedModel& model, const std::filesystem::path& file) {
  if (n.regions.size() != model.region_names().size())
    throw InputError(file.string() + ": a normative model of " + std::to_string(n.regions.size()) + " regions; the model has " +
                     std::to_string(model.region_names().size()));
  for (size_t r = 0; r < n.regions.size(); ++r)
    if (n.regions[r].name != model.region_names()[r] || n.regions[r].model.latents() != model.kappa())
      throw InputError(file.string() + ": its region " + std::to_string(r + 1) + " is '" + n.regions[r].name + "' with " +
                       std::to_string(n.regions[r].model.latents()) + " latents; the model's is '" + model.region_names()[r] + "' with " +
                       std::to_string(model.kappa()) + " (fit it on codes of this model)");
}

ProfileOmnibus omnibus_deviation(const Eigen::MatrixXd& ref_codes, const Eigen::RowVectorXd& code) {
  ProfileOmnibus o;
  o.latents = static_cast<int>(code.size());
  if (ref_codes.rows() <= code.size() + 1) {
    o.note = "needs more reference subjects (" + std::to_string(ref_codes.rows()) + ") than latents (" + std::to_string(code.size()) + ")";
    return o;
  }
  try {
    const ReferenceCohort::Deviation d = ReferenceCohort(ref_codes).deviation(code.transpose());
    o = {o.latents, true, d.distance, d.f_percentile, d.p_value, d.chi2_percentile, "all latents against the reference, exact F"};
  } catch (const InputError& e) {
    o.note = std::string("not computed: ") + e.what();
  }
  return o;
}

void write_tables(const StudyOutput& out, const std::vector<ProfileRegionResult>& regions, size_t reference_n) {
  std::vector<std::vector<std::string>> region_rows, latent_rows;
  for (const ProfileRegionResult& x : regions) {
    region_rows.push_back({x.region, std::to_string(x.code.size()), std::to_string(reference_n), format_number(x.mahalanobis),
                           format_number(x.d2), format_number(x.percentile), format_number(x.p), format_number(x.holm_p),
                           x.deviates ? "yes" : "no", x.flag, format_number(x.chi2_percentile), x.registration});
    for (Eigen::Index k = 0; k < x.code.size(); ++k)
      latent_rows.push_back({x.region, x.region + "_" + std::to_string(k + 1), format_number(x.code[k]),
                             format_number(x.reference_mean[k]), format_number(x.reference_sd[k]), format_number(x.z[k])});
  }
  out.write_csv("results.csv", {"region", "latents", "reference_n", "mahalanobis", "d2", "percentile", "p", "holm_p",
                                "deviates_holm_0.05", "flag", "chi2_percentile", "registration"},
                region_rows);
  out.write_csv("latents.csv", {"region", "latent", "value", "reference_mean", "reference_sd", "z"}, latent_rows);
}

struct ProfileFields {
  Mesh shape;                        // the template's faces and colours on the scan's vertices
  Eigen::VectorXd percentile;        // per vertex: its region's exact percentile (NaN outside regions)
  Eigen::VectorXd scan_displacement; // per vertex: the scan's normal displacement from the decoded reference mean
};

// displacement.ply/.csv: the scan and its decoded code against the decoded reference-mean code (a cohort's
// mean, or the normative mean at the subject's age).
ProfileFields write_displacement(const StudyOutput& out, const TrainedModel& model, const Mesh& scan, const Eigen::RowVectorXd& reference_code,
                                 const Eigen::RowVectorXd& code, const std::vector<ProfileRegionResult>& regions, double mm_per_unit) {
  Eigen::MatrixXd decode(2, code.size());
  decode.row(0) = reference_code;
  decode.row(1) = code;
  const std::vector<Vertices> decoded = model.generate(decode);
  const Mesh& tmpl = model.template_mesh();
  const Vertices normals = vertex_normals(tmpl.V, tmpl.F);
  ProfileFields f{tmpl, Eigen::VectorXd::Constant(tmpl.vertex_count(), std::nan("")), normal_displacement(decoded[0], scan.V, normals) * mm_per_unit};
  f.shape.V = scan.V;
  for (size_t r = 0; r < regions.size(); ++r)
    for (int v : model.region_vertices()[r]) f.percentile[v] = regions[r].percentile;
  write_displacement_files(out.folder() / "displacement", f.shape, vertex_regions(model),
                           {{"scan_vs_reference_mean", f.scan_displacement},
                            {"decoded_vs_reference_mean", normal_displacement(decoded[0], decoded[1], normals) * mm_per_unit},
                            {"region_percentile", f.percentile}});
  return f;
}

// The scan coloured by its regions' percentiles, and its displacement from the reference mean.
void render_figures(StudyOutput& out, const ProfileFields& f, const DistanceUnit& unit) {
  if (!out.figures_possible()) return;
  RenderOptions r;
  r.width = 640;
  r.height = 560;
  r.field = ScalarField{f.percentile, ColourMap::Sequential, 100.0, "region percentile"};
  render_mesh_png(f.shape, out.folder() / "percentile.png", r);
  out.add_figure("percentile.png");
  r.field = ScalarField{f.scan_displacement, ColourMap::Diverging, 0.0, unit.titled("scan - reference mean")};
  render_mesh_png(f.shape, out.folder() / "displacement.png", r);
  out.add_figure("displacement.png");
}

// What a profile compares the subject with: the reference cohort's codes, or a normative model.
struct ProfileReference {
  std::string file;         // the codes CSV (of the normative model's cohort)
  std::size_t n = 0;
  std::string match;
  CodeKind kind = CodeKind::Mu;
  Eigen::MatrixXd codes;    // the cohort's (empty with a normative model)
  std::optional<NormativeFile> normative;
  Eigen::RowVectorXd covariates;  // the subject's design row for the normative model
};

ProfileReference load_reference(const ProfileOptions& o, const TrainedModel& model, const std::string& subject_id) {
  ProfileReference r;
  if (!o.normative.empty()) {
    r.normative = read_normative_file(o.normative);
    check_normative_against_model(*r.normative, model, o.normative);
    r.file = r.normative->reference;
    r.n = r.normative->reference_n;
    r.kind = r.normative->code_kind.value_or(CodeKind::Mu);
    try {
      r.covariates = normative_design_row(*r.normative, o.covariates);
    } catch (const InputError& e) {
      throw InputError(o.normative.string() + ": " + e.what());
    }
    return r;
  }
  const NumericTable reference = read_numeric_table(o.reference, {}, true);
  const std::vector<int> latent_cols = model_latent_columns(model, reference);
  const ReferenceSelection selection = select_reference(o, reference, subject_id);
  require_enough_reference(selection, reference.file, model.kappa());
  r.file = reference.file;
  r.n = selection.members.size();
  r.match = selection.match;
  r.kind = reference_code_kind(reference);
  r.codes = reference_codes(reference, selection.members, latent_cols);
  return r;
}

ProfileSummary make_summary(const StudyOutput& out, const ProfileOptions& o, const std::string& subject_id, const ProfileReference& reference,
                            const Alignment& alignment, const DistanceUnit& unit, const std::vector<ProfileRegionResult>& regions) {
  ProfileSummary s;
  s.header = out.header();
  s.model = fs::absolute(o.model_dir).lexically_normal().string();
  s.subject = subject_id;
  s.scan = o.scan.string();
  s.reference = reference.file;
  s.reference_n = reference.n;
  s.match = reference.match;
  if (reference.normative) {
    s.normative = fs::absolute(o.normative).lexically_normal().string();
    s.age = o.age;
  }
  s.unit = unit.name;
  s.mm_per_unit = unit.mm_per_unit;
  s.alignment = {align_mode_name(*o.align), alignment.rms_before * unit.mm_per_unit, alignment.rms_after * unit.mm_per_unit};
  for (const ProfileRegionResult& x : regions) {
    s.regions.push_back(x);  // its summary part
    if (x.registration == "unreliable") s.unreliable_registration.push_back(x.region);
    if (x.percentile > 95) s.above_95th.push_back(x.region);
    if (x.percentile > 99) s.above_99th.push_back(x.region);
    if (x.deviates) s.deviating.push_back(x.region);
  }
  return s;
}

ProfileOmnibus normative_omnibus(const ProfileReference& r, double age, const Eigen::RowVectorXd& code) {
  ProfileOmnibus o;
  o.latents = static_cast<int>(code.size());
  if (!r.normative->all) {
    o.note = "the normative model has no model of all latents at once";
    return o;
  }
  const NormativeDeviation d = r.normative->all->model.deviation(age, r.covariates, code.transpose());
  return {o.latents, true, std::sqrt(d.t2), d.f_percentile, d.p_value, chi2_percentile(d.t2, static_cast<double>(code.size())),
          "all latents against the normative model at the subject's age, exact F"};
}

}  // namespace

// The progress lines are left to the caller: the study prints nothing while it works.
ProfileResult run_profile(const ProfileOptions& options) {
  check_options(options);
  StudyOutput out(options.out, options.force, StudyKind::Profile, options.command_line);
  const LoadedModel loaded(options.model_dir, options.device, options.threads);
  ProfileOptions o = options;
  o.align = o.registration ? AlignMode::None : resolve_alignment(options.align, loaded.manifest());
  const std::shared_ptr<const TrainedModel> model = loaded.network();
  const std::string subject_id = o.subject.empty() ? o.scan.stem().string() : o.subject;
  const ProfileReference reference = load_reference(o, *model, subject_id);

  // The scan is encoded into the kind of codes the reference holds (code_kind; older files: mu).
  out.set_code_kind(reference.kind);
  const ShapeCoder& coder = loaded.coder(reference.kind);
  StudyScanRequest request{o.scan, subject_id, o.registration, o.registration_regions, o.mm_per_unit, *o.align, ""};
  const StudyScan study_scan = read_study_scan(out, request, loaded, coder);
  const AlignedScan& scan = study_scan.scan;
  const Eigen::RowVectorXd code = coder.encode({scan.mesh.V}).row(0);
  const Screening screening = screen_scan(screening_reference(coder, o.model_dir), scan.raw_size, scan.mesh.V,
                                          o.align == AlignMode::Similarity, code);
  if (screening.verdict == ScreeningVerdict::Outlier && !o.allow_outliers)
    throw InputError(o.scan.string() + ": refused as out of distribution: " + screening.reason + " (--allow-outliers profiles it anyway)");
  ProfileResult result;
  if (reference.normative) {
    const double age = *o.age;
    try {
      result.regions = region_deviations(*model, code, [&](size_t r, const Eigen::VectorXd& c) {
        return from_normative(reference.normative->regions[r].model, age, reference.covariates, c);
      });
    } catch (const InputError& e) {
      throw InputError(o.normative.string() + ": " + e.what());
    }
  } else {
    result.regions = region_deviations(*model, code, cohort_deviations(*model, reference.codes, reference.file));
  }
  mark_registration(result.regions, study_scan.reliability);
  write_tables(out, result.regions, reference.n);
  Eigen::RowVectorXd reference_code(code.size());
  if (reference.normative)
    for (size_t r = 0; r < result.regions.size(); ++r)
      reference_code.segment(static_cast<Eigen::Index>(r) * model->kappa(), model->kappa()) = result.regions[r].reference_mean.transpose();
  else
    reference_code = reference.codes.colwise().mean();
  const DistanceUnit unit = distance_unit(o.mm_per_unit, loaded.manifest(), o.model_dir.string());
  const ProfileFields fields = write_displacement(out, *model, scan.mesh, reference_code, code, result.regions, unit.mm_per_unit);
  render_figures(out, fields, unit);
  if (reference.normative && out.figures_possible()) {
    GrowthChartSubject subject{*o.age, {}};
    for (const ProfileRegionResult& r : result.regions) subject.codes.push_back(r.code);
    render_growth_charts(growth_chart_panels(*reference.normative, reference.covariates, subject), reference.normative->age,
                         out.folder() / "growth_charts.png");
    out.add_figure("growth_charts.png");
  }
  result.summary = make_summary(out, o, subject_id, reference, scan.alignment, unit, result.regions);
  result.summary.max_abs_displacement = fields.scan_displacement.cwiseAbs().maxCoeff();
  result.summary.omnibus = reference.normative ? normative_omnibus(reference, *o.age, code) : omnibus_deviation(reference.codes, code);
  result.summary.screening = screening_note(screening, o.allow_outliers);
  result.summary.registration_fit = study_scan.fit;
  out.commit(result.summary);
  result.folder = out.destination();
  return result;
}

}  // namespace ledvae
