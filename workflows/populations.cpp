#include "workflows/populations.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "analysis/io/csv.h"
#include "analysis/core/errors.h"
#include "analysis/core/files.h"
#include "analysis/io/mesh_io.h"
#include "analysis/shape/model_directory.h"
#include "analysis/core/parallel.h"
#include "analysis/shape/pca_model.h"
#include "analysis/synthetic/phantom.h"
#include "analysis/core/progress.h"

namespace ledvae {

namespace fs = std::filesystem;

int write_phantom(const fs::path& out, int target_vertices, bool force) {
  if (target_vertices < 386 || target_vertices > 2000000)
    throw UsageError("--vertices must be between 386 and 2000000");
  const Phantom phantom = make_phantom(target_vertices);
  if (!phantom.too_small.empty()) {
    std::string names;
    for (const auto& n : phantom.too_small) names += (names.empty() ? "" : ", ") + n;
    std::fprintf(stderr, "warning: at %d vertices these phantom regions have fewer than 3 interior vertices and are left out: %s (use --vertices 5000 for all 12)\n",
                 phantom.mesh.vertex_count(), names.c_str());
  }
  StagedDirectory staged(out, force);
  write_ply(staged.path() / "phantom.ply", phantom.mesh);
  write_file_atomically(staged.path() / "palette.csv", [&](std::ostream& o) {
    o << "name,red,green,blue\n";
    for (const auto& e : phantom.palette)
      o << e.name << ',' << int(e.rgb[0]) << ',' << int(e.rgb[1]) << ',' << int(e.rgb[2]) << '\n';
  });
  staged.commit();
  return phantom.mesh.vertex_count();
}

namespace {
// A region given by name or 0-based index; UsageError naming the option, its text and the regions.
int find_region(const std::string& region, const Template& t, const std::string& option, const std::string& text) {
  for (int r = 0; r < t.region_count(); ++r)
    if (t.regions()[r].name == region) return r;
  if (!region.empty() && region.size() < 7 && region.find_first_not_of("0123456789") == std::string::npos &&
      std::stoi(region) < t.region_count())
    return std::stoi(region);
  std::string names;
  for (const auto& r : t.regions()) names += (names.empty() ? "" : ", ") + r.name;
  throw UsageError("--" + option + " '" + text + "': no region '" + region + "' (regions: " + names + ")");
}
}  // namespace

FactorShift parse_factor_shift(const std::string& text, const Template& t, int k, const std::string& option) {
  const auto a = text.find(':'), b = text.rfind(':');
  if (a == std::string::npos || a == b)
    throw UsageError("--" + option + " '" + text + "': expected region:k:delta, e.g. nose:1:2.0");
  FactorShift s;
  s.region = find_region(text.substr(0, a), t, option, text);
  try {
    const std::string factor = text.substr(a + 1, b - a - 1);
    size_t used = 0;
    s.factor = std::stoi(factor, &used) - 1;
    if (used != factor.size()) throw std::invalid_argument("trailing");
    s.delta = std::stod(text.substr(b + 1), &used);
    if (used != text.size() - b - 1 || !std::isfinite(s.delta)) throw std::invalid_argument("trailing");
  } catch (const std::exception&) {
    throw UsageError("--" + option + " '" + text + "': expected region:k:delta with integer k and numeric delta");
  }
  if (s.factor < 0 || s.factor >= k)
    throw UsageError("--" + option + " '" + text + "': k must be between 1 and " + std::to_string(k));
  return s;
}

RegionAmplitude parse_region_amplitude(const std::string& text, const Template& t) {
  const auto equals = text.find('=');
  if (equals == std::string::npos) throw UsageError("--region-amplitude '" + text + "': expected region=factor, e.g. eyes=0.2");
  RegionAmplitude r;
  r.region = find_region(text.substr(0, equals), t, "region-amplitude", text);
  try {
    size_t used = 0;
    r.factor = std::stod(text.substr(equals + 1), &used);
    if (used != text.size() - equals - 1) throw std::invalid_argument("trailing");
  } catch (const std::exception&) {
    throw UsageError("--region-amplitude '" + text + "': the factor after '=' must be a number");
  }
  if (!(r.factor >= 0 && std::isfinite(r.factor))) throw UsageError("--region-amplitude '" + text + "': the factor must be finite and non-negative");
  return r;
}

namespace {
std::string subject_name(int s) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "subject_%05d", s);
  return buffer;
}
}  // namespace

void write_synthetic_population(const Template& t, const SynthOptions& o, const fs::path& out, bool force,
                                int threads) {
  const SyntheticPopulation p = design_population(t, o);
  StagedDirectory staged(out, force);
  fs::create_directories(staged.path() / "meshes");
  ProgressBar progress("writing synthetic meshes", o.subjects);
  parallel_for(o.subjects, threads, [&](long long s) {
    Mesh mesh;
    mesh.V = synthesize_subject(t, p, o, static_cast<int>(s));
    mesh.F = t.mesh.F;
    PlyWriteOptions options;
    options.colours = false;
    write_ply(staged.path() / "meshes" / (subject_name(static_cast<int>(s)) + ".ply"), mesh, options);
    progress.advance();
  });
  progress.finish();
  write_file_atomically(staged.path() / "factors.csv", [&](std::ostream& f) {
    f << "subject";
    for (const auto& name : p.factor_names) f << ',' << csv_escape(name);
    f << '\n';
    f.precision(17);
    for (int s = 0; s < o.subjects; ++s) {
      f << subject_name(s);
      for (Eigen::Index c = 0; c < p.factors.cols(); ++c) f << ',' << p.factors(s, c);
      f << '\n';
    }
  });
  write_file_atomically(staged.path() / "subjects.csv", [&](std::ostream& f) {
    f << "subject,file,group,age\n";
    char age[32];
    for (int s = 0; s < o.subjects; ++s) {
      std::snprintf(age, sizeof age, "%.2f", p.age[s]);
      f << subject_name(s) << ",meshes/" << subject_name(s) << ".ply," << (p.is_case[s] ? "case" : "control") << ',' << age << '\n';
    }
  });
  nlohmann::json j;
  j["template"] = {{"source", fs::absolute(t.file).lexically_normal().string()}, {"sha256", t.sha256}};
  j["subjects"] = o.subjects;
  j["seed"] = o.seed;
  j["factors_per_region"] = o.factors_per_region;
  j["amplitude"] = o.amplitude;
  j["size_std"] = o.size_std;
  j["fade_hops"] = o.fade_hops;
  j["tangential"] = o.tangential;
  j["smooth"] = o.smooth_iterations;
  j["region_amplitudes"] = nlohmann::json::object();
  for (const auto& r : o.region_amplitudes) j["region_amplitudes"][t.regions()[r.region].name] = r.factor;
  j["region_correlation"] = o.region_correlation;
  j["shift_fraction"] = o.shift_fraction;
  j["shifts"] = nlohmann::json::array();
  for (const auto& s : o.shifts)
    j["shifts"].push_back({{"region", t.regions()[s.region].name}, {"factor", s.factor + 1}, {"delta", s.delta}});
  j["age_case_shift"] = o.age_case_shift;
  j["age_effects"] = nlohmann::json::array();
  for (const auto& s : o.age_effects)
    j["age_effects"].push_back({{"region", t.regions()[s.region].name}, {"factor", s.factor + 1}, {"delta_per_10_years", s.delta}});
  j["factors"] = p.factor_names;
  write_file_atomically(staged.path() / "synth.json", [&](std::ostream& f) { f << write_json_text(j); });
  staged.commit();
}

void write_pca_samples(const fs::path& pca_model, const fs::path& out, int subjects, std::uint64_t seed,
                       double std_scale, bool force, int threads) {
  if (subjects < 1) throw UsageError("--subjects must be at least 1");
  if (!(std_scale >= 0)) throw UsageError("--std-scale must be non-negative");
  const PcaModel model = load_pca_model(pca_model);
  StagedDirectory staged(out, force);
  ProgressBar progress("sampling the PCA model", subjects);
  parallel_for(subjects, threads, [&](long long s) {
    Mesh mesh;
    mesh.V = sample_pca_model(model, seed, static_cast<std::uint64_t>(s), std_scale);
    mesh.F = model.mean.F;
    PlyWriteOptions options;
    options.colours = false;
    char name[32];
    std::snprintf(name, sizeof name, "sample_%05lld.ply", s);
    write_ply(staged.path() / name, mesh, options);
    progress.advance();
  });
  progress.finish();
  staged.commit();
}

}  // namespace ledvae
