// A Gaussian shape population with known factors on any segmented template. Subject s is
//   X_s = c + (1 + size_std * g_s) (T + sum_w sum_k f_{s,w,k} * a * phi_{w,k} - c),
// f, g ~ N(0, 1) from stream s of the seed, T the template, c its centroid, a = amplitude * (bounding
// box diagonal), and phi_{w,k} = n * (w_i u_{w,k,i}) / max_i |w_i u_{w,k,i}|: the k-th lowest Kirchhoff
// eigenvector of region w along the template normal n, faded to zero at the region border by
// w_i = smoothstep(hops from the nearest vertex outside the region / fade_hops). With tangential = R,
// phi_{w,k} also moves R * psi_{w,k} along a tangent direction t_{w,k,i} (a seeded direction projected on
// each vertex's tangent plane), psi_{w,k} the faded (kappa + k)-th eigenvector: real faces move
// tangentially as much as normally, and not in proportion to their normal motion. Shifts and age effects
// are added after the region correlation, so a shifted region's cases differ in that region only.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "analysis/shape/template.h"

namespace ledvae {

struct FactorShift {
  int region = 0;      // index into the template's regions
  int factor = 0;      // 0-based factor index
  double delta = 0.0;  // added to the factor of every case subject
};

struct RegionAmplitude {
  int region = 0;      // index into the template's regions
  double factor = 1.0;  // multiplies the amplitude of every factor of the region
};

struct SynthOptions {
  int subjects = 100;
  std::uint64_t seed = 1;
  int factors_per_region = 5;  // = the default kappa, so that a region's codes and eigenprojections are full rank
  double amplitude = 0.02;   // per-factor peak displacement, fraction of the bounding-box diagonal
  // Per-region multipliers of the amplitude: anatomy does not vary alike everywhere (FLAME's eyeballs
  // at the face's amplitude grow to 36 mm or shrink to 5 mm across a population; real ones vary by ~1 mm).
  std::vector<RegionAmplitude> region_amplitudes;
  double size_std = 0.03;    // relative std of the global size factor (0 disables it)
  int fade_hops = 3;
  // Iterations of neighbour averaging of each factor's displacement field inside its region (0: none).
  // On an irregular template (FLAME: tiny triangles at the eyes, nostrils and lips, noisy vertex
  // normals) the fields fold triangles: at amplitude 0.02 about 1,850 of FLAME's 9,976 faces flip, which
  // no real face does; 20 iterations of this smoothing halve it (710-910 flipped, measured).
  int smooth_iterations = 0;
  double tangential = 0.0;   // peak tangential displacement relative to the normal one (0: along normals only)
  // Factor k of every region shares a common part: f_{s,w,k} = sqrt(1 - r) e_{s,w,k} + sqrt(r) g_{s,k}, so
  // that same-index factors of two regions correlate by r (real faces: a broad nose comes with other traits).
  double region_correlation = 0.0;
  std::vector<FactorShift> shifts;
  double shift_fraction = 0.5;  // share of subjects that are cases (only when shifts are given)
  // A covariate: age_s = 50 + 10 (e_s + age_case_shift * case_s), e_s ~ N(0, 1) from its own stream;
  // each age effect adds delta * (age_s - 50) / 10 to its factor (a confounder when age_case_shift != 0).
  std::vector<FactorShift> age_effects;
  double age_case_shift = 0.0;
};

struct SyntheticPopulation {
  Eigen::MatrixXd fields;                  // (3N) x (R * k): phi_{w,k} scaled by a, interleaved xyz
  std::vector<std::string> factor_names;   // "<region>_<k>" (1-based k), then "size"
  std::vector<char> is_case;               // per subject
  Eigen::MatrixXd factors;                 // subjects x (R * k + 1), the last column is the size factor
  Eigen::VectorXd age;                     // per subject, years
};

// Fields, case assignment (a seeded choice of round(fraction * subjects) subjects) and all factors.
SyntheticPopulation design_population(const Template& t, const SynthOptions& options);
// The vertices of subject s.
Vertices synthesize_subject(const Template& t, const SyntheticPopulation& p, const SynthOptions& o, int s);

}  // namespace ledvae
