// `study profile`: one subject's normative profile. The scan is encoded through the trained model
// (optionally Procrustes-aligned to the model's mean shape first); per region its code is compared
// with a reference cohort's codes (Mahalanobis distance, chi^2 and exact F percentiles, per-latent z),
// and the scan's per-vertex displacement from the decoded reference-mean code is written for maps.
#include <cstdio>
#include <iostream>
#include <memory>

#include "analysis/alignment.h"
#include "analysis/coordinate_cache.h"
#include "analysis/csv.h"
#include "analysis/errors.h"
#include "analysis/files.h"
#include "analysis/mesh_io.h"
#include "analysis/model_directory.h"
#include "analysis/normals.h"
#include "analysis/stats/mahalanobis.h"
#include "encoder/runtime.h"
#include "encoder/trained_model.h"
#include "studies/effect_maps.h"
#include "studies/options.h"
#include "studies/studies.h"
#include "studies/study_data.h"
#include "viz/display.h"
#include "viz/render.h"

namespace ledvae {

namespace fs = std::filesystem;

namespace {

struct MatchRule {
  std::string column, value;
};

// "sex=F,age_band" -> {sex, F}, {age_band, ""}: a bare column takes the subject's own value later.
std::vector<MatchRule> parse_match(const std::string& text) {
  std::vector<MatchRule> rules;
  for (const std::string& item : split_list(text)) {
    const size_t eq = item.find('=');
    if (eq == 0) throw UsageError("--match '" + item + "': expected column or column=value");
    rules.push_back(eq == std::string::npos ? MatchRule{item, ""} : MatchRule{item.substr(0, eq), item.substr(eq + 1)});
  }
  return rules;
}

}  // namespace

int profile_study(const std::vector<std::string>& args, const std::string& command_line) {
  po::options_description o("options");
  o.add_options()
      ("model", po::value<std::string>()->required(), "trained model directory")
      ("reference", po::value<std::string>()->required(), "codes CSV of the reference cohort (ledvae encode)")
      ("reference-subjects", po::value<std::string>(), "subjects CSV of the reference cohort, for --match")
      ("match", po::value<std::string>()->default_value(""), "restrict the reference to subjects sharing these values: column=value, or a bare column for the --subject's own value in --reference-subjects (e.g. sex,age_band)")
      ("scan", po::value<std::string>()->required(), "the subject's mesh, in the model's template correspondence")
      ("subject", po::value<std::string>(), "the subject's id (default: the scan's file stem); its own row in --reference-subjects, if any, gives bare --match values and is left out of the reference")
      ("align", po::value<std::string>()->default_value("none"), "none, rigid or similarity Procrustes alignment to the model's mean shape (use what the reference codes were encoded with)")
      ("out", po::value<std::string>()->default_value("results/profile"), "results folder")
      ("force", po::bool_switch(), "replace --out if it exists")
      ("threads", po::value<int>()->default_value(0), "LibTorch threads (0: all cores)")
      ("device", po::value<std::string>()->default_value("cpu"), "cpu or cuda");
  po::variables_map vm;
  if (!parse_options("study profile", "--model MODEL_DIR --reference codes.csv --scan FILE [--reference-subjects CSV --match sex=F] [--align rigid]",
                     "Per region: the Mahalanobis distance of the subject's code from the reference cohort, its chi^2(kappa)\n"
                     "percentile (and the exact F-based one for a new draw), per-latent z-scores, flags above the 95th and\n"
                     "99th percentile; the per-vertex displacement of the scan from the decoded reference mean.",
                     o, args, vm))
    return 0;
  const std::string align = vm["align"].as<std::string>();
  if (align != "none" && align != "rigid" && align != "similarity") throw UsageError("--align '" + align + "': expected none, rigid or similarity");
  std::vector<MatchRule> rules = parse_match(vm["match"].as<std::string>());
  if (!rules.empty() && !vm.count("reference-subjects")) throw UsageError("--match needs --reference-subjects");
  StagedDirectory out(vm["out"].as<std::string>(), vm["force"].as<bool>());

  configure_torch({vm["device"].as<std::string>(), threads_option(vm)});
  const auto model = TrainedModel::load(vm["model"].as<std::string>(), vm["device"].as<std::string>());
  const NumericTable reference = read_numeric_table(vm["reference"].as<std::string>(), {}, true);
  const std::vector<int> latent_cols = model_latent_columns(*model, reference);
  const fs::path scan = vm["scan"].as<std::string>();
  const std::string subject_id = vm.count("subject") ? vm["subject"].as<std::string>() : scan.stem().string();
  const std::string excluded = vm.count("subject") ? subject_id : std::string();  // only an explicit --subject leaves the reference
  std::vector<size_t> members;
  std::string match_text;
  if (rules.empty()) {
    for (size_t i = 0; i < reference.ids.size(); ++i)
      if (reference.ids[i] != excluded) members.push_back(i);
  } else {
    const CsvTable subjects = read_csv(vm["reference-subjects"].as<std::string>());
    const std::vector<size_t> rows = match_subjects(subjects, reference.ids, reference.file, true);
    std::vector<int> cols;
    for (MatchRule& r : rules) {
      cols.push_back(subjects.column(r.column));
      if (!r.value.empty()) continue;
      const int id_col = subjects.column("subject");
      for (size_t row = 0; row < subjects.rows.size() && r.value.empty(); ++row)
        if (subjects.rows[row][static_cast<size_t>(id_col)] == subject_id) r.value = subjects.rows[row][static_cast<size_t>(cols.back())];
      if (r.value.empty())
        throw InputError(subjects.file + ": --match " + r.column + " takes the value of subject '" + subject_id +
                         "', which has no row (or an empty cell) there; give --subject or column=value");
    }
    for (const MatchRule& r : rules) match_text += (match_text.empty() ? "" : ",") + r.column + "=" + r.value;
    for (size_t i = 0; i < rows.size(); ++i) {
      bool keep = reference.ids[i] != excluded;
      for (size_t k = 0; k < rules.size(); ++k) keep = keep && subjects.rows[rows[i]][static_cast<size_t>(cols[k])] == rules[k].value;
      if (keep) members.push_back(i);
    }
  }
  const int kappa = model->kappa(), R = static_cast<int>(model->region_names().size());
  if (static_cast<int>(members.size()) <= kappa)
    throw InputError(reference.file + ": " + std::to_string(members.size()) + " reference subject(s)" +
                     (rules.empty() ? "" : " match " + match_text) + "; a profile on " + std::to_string(kappa) +
                     " latents per region needs at least " + std::to_string(kappa + 1));

  Mesh mesh = read_mesh(scan);
  check_mesh_against_template(mesh, model->template_mesh().vertex_count(), scan.string());
  Alignment alignment;
  if (align != "none") {
    alignment = procrustes(mesh.V, model->mean_shape(), align == "similarity");
    mesh.V = apply_alignment(alignment, mesh.V);
  }
  const Eigen::MatrixXd code = model->encode({mesh.V});
  Eigen::MatrixXd ref_codes(static_cast<Eigen::Index>(members.size()), static_cast<Eigen::Index>(latent_cols.size()));
  for (size_t i = 0; i < members.size(); ++i)
    for (size_t k = 0; k < latent_cols.size(); ++k) ref_codes(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = reference.values(static_cast<Eigen::Index>(members[i]), latent_cols[k]);

  std::vector<std::vector<std::string>> region_rows, latent_rows;
  nlohmann::json regions = nlohmann::json::array(), flagged95 = nlohmann::json::array(), flagged99 = nlohmann::json::array();
  Eigen::VectorXd region_percentile(R);
  for (int r = 0; r < R; ++r) {
    const std::string& name = model->region_names()[static_cast<size_t>(r)];
    std::unique_ptr<ReferenceCohort> cohort;
    try {
      cohort = std::make_unique<ReferenceCohort>(ref_codes.middleCols(r * kappa, kappa));
    } catch (const InputError& e) {
      throw InputError(reference.file + ", region '" + name + "': " + e.what());
    }
    const ReferenceCohort::Deviation d = cohort->deviation(code.row(0).segment(r * kappa, kappa).transpose());
    region_percentile[r] = d.chi2_percentile;
    const std::string flag = d.chi2_percentile > 99 ? "above_99th" : d.chi2_percentile > 95 ? "above_95th" : "";
    if (d.chi2_percentile > 95) flagged95.push_back(name);
    if (d.chi2_percentile > 99) flagged99.push_back(name);
    region_rows.push_back({name, std::to_string(kappa), std::to_string(members.size()), format_number(d.distance), format_number(d.d2),
                           format_number(d.chi2_percentile), format_number(d.f_percentile), flag});
    regions.push_back({{"region", name}, {"mahalanobis", d.distance}, {"chi2_percentile", d.chi2_percentile}, {"flag", flag}});
    for (int k = 0; k < kappa; ++k)
      latent_rows.push_back({name, name + "_" + std::to_string(k + 1), format_number(code(0, r * kappa + k)),
                             format_number(cohort->mean()[k]), format_number(cohort->sd()[k]), format_number(d.z[k])});
  }
  write_csv_table(out.path() / "results.csv",
                  {"region", "latents", "reference_n", "mahalanobis", "d2", "chi2_percentile", "f_percentile", "flag"}, region_rows);
  write_csv_table(out.path() / "latents.csv", {"region", "latent", "value", "reference_mean", "reference_sd", "z"}, latent_rows);

  Eigen::MatrixXd decode(2, code.cols());
  decode.row(0) = ref_codes.colwise().mean();
  decode.row(1) = code.row(0);
  const std::vector<Vertices> decoded = model->generate(decode);
  const Mesh& tmpl = model->template_mesh();
  const Vertices normals = vertex_normals(tmpl.V, tmpl.F);
  const std::vector<std::string> vertex_region = vertex_regions(*model);
  Eigen::VectorXd percentile_field = Eigen::VectorXd::Constant(tmpl.vertex_count(), std::nan(""));
  for (int r = 0; r < R; ++r)
    for (int v : model->region_vertices()[static_cast<size_t>(r)]) percentile_field[v] = region_percentile[r];
  Mesh shape = tmpl;
  shape.V = mesh.V;
  write_displacement_files(out.path() / "displacement", shape, vertex_region,
                           {{"scan_vs_reference_mean", normal_displacement(decoded[0], mesh.V, normals)},
                            {"decoded_vs_reference_mean", normal_displacement(decoded[0], decoded[1], normals)},
                            {"region_chi2_percentile", percentile_field}});
  nlohmann::json summary = study_provenance("profile", command_line);
  if (display_available()) {  // the scan coloured by its regions' percentiles, and its displacement from the reference mean
    RenderOptions r;
    r.width = 640;
    r.height = 560;
    r.field = ScalarField{percentile_field, ColourMap::Sequential, 100.0, "region percentile"};
    render_mesh_png(shape, out.path() / "percentile.png", r);
    r.field = ScalarField{normal_displacement(decoded[0], mesh.V, normals), ColourMap::Diverging, 0.0, "scan - reference mean (units)"};
    render_mesh_png(shape, out.path() / "displacement.png", r);
    summary["figures"] = {"percentile.png", "displacement.png"};
  } else {
    record_figures_skipped(summary);
  }
  summary["model"] = fs::absolute(vm["model"].as<std::string>()).lexically_normal().string();
  summary["subject"] = subject_id;
  summary["scan"] = scan.string();
  summary["reference"] = reference.file;
  summary["reference_n"] = members.size();
  summary["match"] = match_text;
  summary["alignment"] = {{"mode", align}, {"rms_before", alignment.rms_before}, {"rms_after", alignment.rms_after}};
  summary["regions"] = regions;
  summary["above_95th"] = flagged95;
  summary["above_99th"] = flagged99;
  write_file_atomically(out.path() / "summary.json", [&](std::ostream& f) { f << write_json_text(summary); });
  out.commit();
  std::printf("%s against %zu reference subjects%s\n", summary["subject"].get<std::string>().c_str(), members.size(),
              rules.empty() ? "" : (" (" + match_text + ")").c_str());
  std::printf("%-14s %12s %12s  %s\n", "region", "Mahalanobis", "percentile", "flag");
  for (const auto& row : region_rows)
    std::printf("%-14s %12.2f %12.1f  %s\n", row[0].c_str(), std::stod(row[3]), std::stod(row[5]), row[7].c_str());
  std::cout << "results: " << out.destination().string() << "\n";
  return 0;
}

}  // namespace ledvae
