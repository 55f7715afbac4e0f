// Whether a scan looks like the model's training population before its code is trusted. Measured:
// its RMS vertex distance to the model's mean shape (after the same alignment as encoding), against
// the training meshes' own distances; its size (RMS distance of the vertices to their centroid)
// against the mean shape's, where a unit mix-up shows as a factor near a power of ten; and the
// largest |mu| of its code, whose prior is N(0, 1). Verdicts: "ok", "unusual" (beyond the training
// population but within the limits; kept, and said so), "outlier" (refused unless allowed).
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "analysis/geometry/alignment.h"
#include "analysis/geometry/mesh.h"

namespace ledvae {

class ShapeCoder;

struct ScreeningLimits {
  double unusual_rms = 1.0, outlier_rms = 3.0;  // times the training split's largest RMS distance
  double size_ratio = 1.5;                      // refused outside [1 / r, r] of the mean shape's size
  double unusual_code = 5.0, outlier_code = 10.0;  // largest |mu|
};

// The training split's RMS distances to the mean shape, from the model's coordinate cache (without
// the cache largest_training_rms is 0 and the distance is not checked).
struct ScreeningReference {
  Vertices mean_shape;
  double mean_size = 0;            // of the mean shape
  double largest_training_rms = 0;
  double training_rms_q99 = 0;
  ScreeningLimits limits;
};
ScreeningReference screening_reference(const ShapeCoder& model, const std::filesystem::path& model_dir);

enum class ScreeningVerdict { Ok, Unusual, Outlier };
const char* screening_verdict_name(ScreeningVerdict verdict);  // "ok", "unusual", "outlier"

struct Screening {
  double rms_to_mean = 0;     // model units, after alignment
  double rms_ratio = 0;       // rms_to_mean / the largest training RMS distance
  double size_ratio = 1;      // the scan's size / the mean shape's (before alignment)
  double largest_code = 0;    // max |mu|
  ScreeningVerdict verdict = ScreeningVerdict::Ok;
  std::string reason;         // what was measured and the likely cause; empty when ok
};

// raw_size: vertex_spread of the scan as read; aligned: after the encoding's alignment (scale_aligned:
// a similarity, which absorbs a unit factor, so the size is not checked); mu: its code.
Screening screen_scan(const ScreeningReference& reference, double raw_size, const Vertices& aligned, bool scale_aligned,
                      const Eigen::RowVectorXd& mu);
// "ok", or "<verdict>: <reason>", for the codes CSV's screening column.
std::string screening_note(const Screening& s, bool allowed);

}  // namespace ledvae
