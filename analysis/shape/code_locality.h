// Does a change in one region move that region's codes and no other's? (`study locality`, and its short
// form in `train`.) For each region p and each of the first `meshes` reference meshes X, X is perturbed on
// p's vertices only, every perturbation multiplied by p's border fade (geometry/graph.h), so that no vertex
// outside p moves:
//   modes: +-1 sd along each of p's first `modes` natural modes (PCA of p's vertices over the training
//          rows of the cache, the displacement X - M in xyz);
//   bumps: `bumps` smooth random bumps along the template normals (a Gaussian of half the region's RMS
//          radius around a seeded vertex of p, random sign), scaled to the RMS of the first mode's.
// change[p][w] is the mean over meshes, perturbations and w's kappa components of
// |c_wk(X') - c_wk(X)| / sd_wk, sd the codes' standard deviation over all the reference meshes.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/model_directory.h"

namespace ledvae {

struct LocalityProbe {
  int modes = 3;           // natural modes per region, each at +1 and -1 sd
  int bumps = 4;           // smooth random bumps per region
  int meshes = 40;         // reference meshes perturbed (the first ones)
  int fade_hops = 3;       // edges over which a perturbation fades to zero at the region border
  std::uint64_t seed = 1;  // of the bumps
};

// Raw meshes in template correspondence -> codes (M x regions * kappa), regions in the model's order.
using MeshEncoder = std::function<Eigen::MatrixXd(const std::vector<Vertices>&)>;

struct CodeLocality {
  std::vector<Eigen::MatrixXd> codes;   // per encoder: the codes of the reference meshes
  std::vector<Eigen::MatrixXd> change;  // per encoder: regions x regions (perturbed region x code region)
  int meshes = 0, perturbations_per_region = 0;
};

// on_region (optional) is called after each region, for progress.
CodeLocality measure_code_locality(const PreparedModel& model, const CoordinateCache& cache, const std::vector<long long>& train_rows,
                                   const std::vector<Vertices>& reference, const std::vector<MeshEncoder>& encoders, int kappa,
                                   const LocalityProbe& probe, const std::function<void()>& on_region = {});

// The off-diagonal share of a square matrix of non-negative changes: sum off the diagonal / sum (0: local).
double off_diagonal_share(const Eigen::MatrixXd& change);

}  // namespace ledvae
