#include "workflows/scan_screening.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/model_directory.h"
#include "workflows/shape_coder.h"

#include "analysis/core/enum_names.h"

namespace ledvae {

namespace {

double rms_distance(const Vertices& a, const Vertices& b) { return std::sqrt((a - b).rowwise().squaredNorm().mean()); }

std::string printed(const char* format, double a, double b = 0, double c = 0) {
  char text[256];
  std::snprintf(text, sizeof text, format, a, b, c);
  return text;
}

// "x1000 (millimetres against metres?)" for a ratio near a known unit factor; empty otherwise.
std::string unit_factor(double ratio) {
  struct Unit {
    double factor;
    const char* what;
  };
  static const Unit units[] = {{1000, "millimetres against metres"}, {100, "centimetres against metres"},
                               {10, "millimetres against centimetres"}, {25.4, "millimetres against inches"}};
  for (const Unit& u : units)
    for (const double f : {u.factor, 1 / u.factor})
      if (std::fabs(std::log(ratio / f)) < std::log(1.25))
        return printed(f > 1 ? "x%g" : "x1/%g", f > 1 ? f : 1 / f) + " (" + u.what + (f > 1 ? "" : ", the other way") + "?)";
  return "";
}

}  // namespace

const char* screening_verdict_name(ScreeningVerdict verdict) {
  static constexpr EnumName<ScreeningVerdict> names[] = {
      {ScreeningVerdict::Ok, "ok"}, {ScreeningVerdict::Unusual, "unusual"}, {ScreeningVerdict::Outlier, "outlier"}};
  return enum_name(names, verdict);
}

std::string screening_note(const Screening& s, bool allowed) {
  if (s.verdict == ScreeningVerdict::Ok) return "ok";
  return std::string(screening_verdict_name(s.verdict)) + (allowed && s.verdict == ScreeningVerdict::Outlier ? " (allowed)" : "") + ": " +
         s.reason;
}

ScreeningReference screening_reference(const ShapeCoder& model, const std::filesystem::path& model_dir) {
  const ModelDirectory dir(model_dir);
  ScreeningReference r;
  r.mean_shape = model.mean_shape();
  r.mean_size = vertex_spread(r.mean_shape);
  // A model directory without its coordinate cache (deleted to save space) keeps the size and code
  // checks; the distance check needs the training meshes.
  if (!std::filesystem::exists(dir.coordinates_file())) return r;
  const SplitSubjects train = dir.split("train");
  const CoordinateCache cache(dir.coordinates_file());
  std::vector<double> distances;
  const size_t step = std::max<size_t>(1, train.cache_rows.size() / 2000);  // at most about 2,000 meshes
  for (size_t i = 0; i < train.cache_rows.size(); i += step)
    distances.push_back(rms_distance(cache.subject(train.cache_rows[i]), model.mean_shape()));
  std::sort(distances.begin(), distances.end());
  if (!distances.empty()) {
    r.largest_training_rms = distances.back();
    r.training_rms_q99 = distances[static_cast<size_t>(0.99 * static_cast<double>(distances.size() - 1))];
  }
  return r;
}

Screening screen_scan(const ScreeningReference& reference, double raw_size, const Vertices& aligned, bool scale_aligned,
                      const Eigen::RowVectorXd& mu) {
  const ScreeningLimits& l = reference.limits;
  Screening s;
  s.rms_to_mean = rms_distance(aligned, reference.mean_shape);
  s.rms_ratio = reference.largest_training_rms > 0 ? s.rms_to_mean / reference.largest_training_rms : 0;
  s.size_ratio = reference.mean_size > 0 ? raw_size / reference.mean_size : 1;
  s.largest_code = mu.size() ? mu.cwiseAbs().maxCoeff() : 0;
  std::vector<std::string> outlier, unusual;
  if (!scale_aligned && !(s.size_ratio <= l.size_ratio && s.size_ratio >= 1 / l.size_ratio)) {
    const std::string unit = unit_factor(s.size_ratio);
    outlier.push_back(printed("its size is %.4g times the model's mean shape", s.size_ratio) +
                      (unit.empty() ? std::string(" (a coordinate far out, or another object?)") : "; looks like a unit mismatch: " + unit));
  }
  if (!std::isfinite(s.rms_ratio) || s.rms_ratio > l.outlier_rms)
    outlier.push_back(printed("its RMS distance to the mean shape is %.4g, %.3g times the largest of the training meshes", s.rms_to_mean,
                              s.rms_ratio));
  else if (s.rms_ratio > l.unusual_rms)
    unusual.push_back(printed("RMS distance to the mean shape %.3g times the largest of the training meshes", s.rms_ratio));
  if (!std::isfinite(s.largest_code) || s.largest_code > l.outlier_code)
    outlier.push_back(printed("its code reaches |mu| = %.4g (the prior is N(0, 1))", s.largest_code));
  else if (s.largest_code > l.unusual_code)
    unusual.push_back(printed("code reaches |mu| = %.3g", s.largest_code));
  const std::vector<std::string>& why = outlier.empty() ? unusual : outlier;
  s.verdict = !outlier.empty() ? ScreeningVerdict::Outlier : !unusual.empty() ? ScreeningVerdict::Unusual : ScreeningVerdict::Ok;
  for (const std::string& w : why) s.reason += (s.reason.empty() ? "" : "; ") + w;
  return s;
}

}  // namespace ledvae
