#include "studies/study_scan.h"

#include <algorithm>

#include "analysis/core/errors.h"
#include "analysis/io/mesh_io.h"
#include "studies/json_fields.h"
#include "viz/render.h"
#include "workflows/loaded_model.h"
#include "workflows/region_reliability.h"
#include "workflows/shape_coder.h"

namespace ledvae {

namespace {

template <class F> void fields(RegistrationFit& r, const F& f) {
  f("distance_median", r.distance_median), f("distance_p95", r.distance_p95), f("support_share", r.support_share), f("unit", r.unit),
      f("warnings", r.warnings);
}

}  // namespace

LEDVAE_JSON_FROM_FIELDS(RegistrationFit)

namespace {

ScanReliability recorded_reliability(const StudyScanRequest& r) {
  if (r.registration_regions.empty()) return {};
  const RegionReliabilityTable table = read_region_reliability(r.registration_regions);
  const auto it = table.find(r.subject);
  if (it == table.end())
    throw InputError(r.registration_regions.string() + ": no rows for subject '" + r.subject + "' (the scan's file stem, or --subject)");
  return it->second;
}

void render_registration_figures(StudyOutput& out, const std::string& prefix, const Mesh& scan, const Mesh& registered,
                                 const Eigen::VectorXd& distance, const Eigen::VectorXd& supported, const std::string& unit) {
  if (!out.figures_possible()) return;
  RenderOptions view;
  view.width = 640;
  view.height = 560;
  render_mesh_png(scan, out.folder() / (prefix + "scan.png"), view);
  out.add_figure(prefix + "scan.png");
  // Where the scan has holes the nearest scan point is across the hole: those vertices are drawn at the
  // top of the supported vertices' range rather than stretching the scale.
  double top = 0;
  for (Eigen::Index i = 0; i < distance.size(); ++i)
    if (supported[i] > 0) top = std::max(top, distance[i]);
  view.field = ScalarField{distance.cwiseMin(top), ColourMap::Sequential, 0.0, "distance to the scan (" + unit + "; holes at the top)"};
  render_mesh_png(registered, out.folder() / (prefix + "fit_distance.png"), view);
  out.add_figure(prefix + "fit_distance.png");
}

// A raw scan registered into the model's correspondence; its fit is written beside the study's files.
StudyScan registered_scan(StudyOutput& out, const StudyScanRequest& request, const LoadedModel& model) {
  RegisterOptions ro = *request.registration;
  if (!ro.mm_per_unit) ro.mm_per_unit = request.mm_per_unit;
  const ScanRegistrar registrar(ro, model);
  const ShapeCoder& coder = model.coder(CodeKind::Eigenprojection);
  const ScanRegistrar::Result r = registrar.register_file(request.file);
  StudyScan s;
  const RegistrationQuality quality = registrar.quality(r);
  for (const RegionReliability& g : quality.regions) s.reliability[g.region] = g.reliable;
  s.fit = RegistrationFit{quality.distance_median, quality.distance_p95, quality.support_share, registrar.unit(), quality.warnings};
  const Mesh registered{r.fit.registered.V, coder.template_mesh().F, {}};
  write_ply(out.folder() / (request.prefix + "registered.ply"), registered);
  Eigen::VectorXd supported(r.fit.distance.size()), distance = r.fit.distance * registrar.mm_per_unit();
  for (Eigen::Index i = 0; i < supported.size(); ++i) supported[i] = r.fit.supported[static_cast<size_t>(i)] ? 1 : 0;
  PlyWriteOptions fit;
  fit.scalars = {{"fit_distance", distance}, {"supported", supported}};
  write_ply(out.folder() / (request.prefix + "fit.ply"), registered, fit);
  render_registration_figures(out, request.prefix, r.scan, registered, distance, supported, registrar.unit());
  s.scan = AlignedScan{registered, Alignment(), vertex_spread(registered.V)};
  return s;
}

}  // namespace

StudyScan read_study_scan(StudyOutput& out, const StudyScanRequest& request, const LoadedModel& model, const ShapeCoder& coder) {
  if (request.registration) return registered_scan(out, request, model);
  StudyScan s;
  s.reliability = recorded_reliability(request);
  s.scan = read_aligned_scan(coder, request.file, request.align);
  return s;
}

}  // namespace ledvae
