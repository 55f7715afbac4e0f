// Registration of a raw scan (any topology, any vertex order, holes and crops, any pose) into the
// template's correspondence, in the model's frame:
//   1. pose: a multi-start similarity ICP of the scan's vertices onto the model's mean shape;
//   2. prior: the trained generator's code z (and the pose) fitted by Gauss-Newton to a robust,
//      symmetric, point-to-plane closest-point distance, with ||z||^2 as the prior;
//   2b. optionally, the correspondence along the surface moved towards the scan points of matching local
//      shape (analysis/geometry/feature_refinement.h), where the prior's shape space lacks the scan's;
//   3. free form from G(z), topology kept: by default each vertex moved along its normal onto the scan
//      (analysis/geometry/normal_refinement.h), or optimal-step non-rigid ICP (analysis/geometry/nicp.h).
// Vertices that no scan point supports stay where the prior puts them and are flagged. Torch-free:
// the generator is a function from codes (rows) to meshes.
#pragma once
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "analysis/geometry/alignment.h"
#include "analysis/geometry/feature_refinement.h"
#include "analysis/geometry/landmark_pairs.h"
#include "analysis/geometry/mesh.h"
#include "analysis/geometry/nicp.h"
#include "analysis/geometry/normal_refinement.h"
#include "analysis/geometry/surface_index.h"

namespace ledvae {

// Codes (M x latent, in the model's code units) -> M meshes in template order, model frame.
using Generator = std::function<std::vector<Vertices>(const Eigen::MatrixXd& codes)>;

struct RegistrationModel {
  Mesh template_mesh;   // faces and, as V, the mean shape
  Generator generator;  // empty: no prior (NICP from the mean shape)
  int latent_size = 0;
};

enum class FitStages { PriorThenNicp, PriorThenNormal, PriorOnly, NicpOnly };
FitStages parse_fit_stages(const std::string& text);  // prior+nicp, prior+normal, prior, nicp; UsageError naming --fit
const char* fit_stages_name(FitStages stages);

struct RegistrationOptions {
  FitStages stages = FitStages::PriorThenNormal;
  bool fit_scale = false;        // keep the similarity's scale in the output (else rigid after the pose search)
  double noise = 0.0005;         // expected scan noise, model units (the prior fit's residual scale)
  double max_distance = 0.01;    // model units (register: --max-distance-mm): matches within this are trusted whatever the median
                                 // distance (the cut-off is max(3 x median, this)); holes and crops are
                                 // rejected by the boundary test, not by distance
  double prior_weight = 1e-3;    // lambda in  mean r^2 / noise^2 + lambda ||z||^2
  // Cauchy-weighted residuals in the prior fit (iteratively reweighted): for scans with hair, clothing or
  // anatomy the template lacks; on clean scans it costs accuracy (README, measured), hence off.
  bool robust_prior_fit = false;
  int prior_iterations = 30;  // from a pose search 5-7 mm off, 20 steps left a face-regions fit half-way (4.7 mm; 0.24 at 30)
  int jacobian_every = 5;        // the generator's Jacobian is recomputed every this many steps
  double jacobian_step = 0.25;   // central differences of the generator, code units
  int scan_points = 6000;        // scan vertices used for the pose and the scan -> template term
  NicpOptions nicp;
  NormalRefinementOptions normal;
  // After the prior, before the free form: the correspondence along the surface corrected by local shape
  // (analysis/geometry/feature_refinement.h); its radii in model units (register sets them from mm).
  // Template vertices whose matches the pose and the prior fit use (empty: all): the regions a scan shows
  // as anatomy (a face without the hair over the scalp, the shirt at the neck). Faces with a vertex outside
  // are not matched by scan points either. The free form still moves every vertex.
  std::vector<bool> trusted_vertices;
  bool features = false;
  FeatureRefinementOptions feature;
  // With landmarks, non-rigid ICP also pulls the template's landmark vertices onto them (Amberg et al.'s
  // landmark term; transfer-pca carries a model with its landmarks this way). Off: landmarks only start the pose.
  bool nicp_follows_landmarks = false;
  int threads = 1;
};

struct Registration {
  Mesh registered;                 // template faces, fitted vertices, model frame
  Eigen::RowVectorXd code;         // the prior's z (empty without a prior)
  Alignment pose;                  // scan frame -> model frame
  Eigen::VectorXd distance;        // per template vertex: distance to the scan surface (model units)
  std::vector<bool> supported;     // per template vertex
  double rigid_residual = 0;       // median scan-to-mean-shape distance after the pose search
  double inlier_share = 0;         // of scan points matched in the pose search
  double distance_mean = 0, distance_median = 0, distance_p95 = 0;  // over supported vertices
  double support_share = 0;
  double landmark_distance = -1;   // with landmarks: mean distance, model frame, from the registered
                                   // mesh's landmark vertices to the scan's landmarks (-1: none given)
};

// With landmarks (at least three, not on one line), the pose starts from their Procrustes fit onto the
// mean shape's landmark vertices instead of the multi-start search (any pose, even upside down).
Registration register_scan(const Mesh& scan, const RegistrationModel& model, const RegistrationOptions& options,
                           const LandmarkPairs* landmarks = nullptr);

// Per face: whether all three of its vertices are in `vertices` (empty in, empty out: every face).
std::vector<bool> faces_within(const Faces& F, const std::vector<bool>& vertices);

// InputError unless the pairs can fix a pose: at least three, not all on one line.
void check_landmark_pairs(const LandmarkPairs& pairs);

// The q-quantile (0..1, nearest rank) of the values where mask holds (all when mask is empty).
double masked_quantile(const Eigen::VectorXd& values, const std::vector<bool>& mask, double q);

// The mean of the values where mask holds (all when mask is empty); 0 when none does.
double masked_mean(const Eigen::VectorXd& values, const std::vector<bool>& mask);

}  // namespace ledvae
