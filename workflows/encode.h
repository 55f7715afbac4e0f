// `ledvae encode`: scans -> codes CSV of a model directory (its exact local eigenprojections by
// default, or the trained encoder's mu), with validation, optional Procrustes alignment to the model's
// mean shape, out-of-distribution screening, and --skip-bad (rejected scans listed in rejected.csv).
#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "analysis/geometry/alignment.h"
#include "analysis/geometry/mesh.h"
#include "analysis/shape/dataset.h"
#include "encoder/runtime.h"
#include "workflows/register.h"
#include "workflows/shape_coder.h"

namespace ledvae {

class ShapeCoder;

struct EncodeOptions {
  std::filesystem::path model_dir;
  Dataset scans;
  std::filesystem::path out;          // codes.csv
  // Eigenprojection: exact, local by construction, what the studies should read (README, "Which codes").
  CodeKind codes = CodeKind::Eigenprojection;
  std::optional<AlignMode> align;      // none: what the model was prepared with (encode --align model)
  bool with_sigma = false;
  bool skip_bad = false;
  bool allow_outliers = false;         // encode scans the screening calls outliers (marked in the CSV)
  std::filesystem::path template_file; // optional: the scans' template, checked against the model's
  // Raw scans: each is first registered into the template's correspondence (workflows/register.h,
  // with these options; model_dir, threads and device are taken from here; a model that is prepared but
  // not trained registers free-form, --fit nicp), then encoded; `align` is then none.
  std::optional<RegisterOptions> registration;
  Device device = Device::Cpu;
  int threads = 0;
};

struct EncodeReport {
  int rank = 0;                           // under mpirun: this process's rank; rank 0 alone encodes, writes and reports
  int encoded = 0, rejected = 0;
  int unusual = 0, outliers_allowed = 0;  // screening verdicts among the encoded
  int registration_warnings = 0;          // --register: scans registered with a poor-fit warning
  AlignMode align = AlignMode::None;      // the alignment used (options.align, or the model's)
  double mean_residual_before = 0, mean_residual_after = 0;  // alignment RMS, raw units
  double seconds = 0;
  bool fitted_codes = false;              // a GAN's codes, fitted by optimisation (it has no encoder)
};

EncodeReport encode_scans(const EncodeOptions& options);

// A scan read and checked against the model's template (InputError naming the file), then aligned to
// the model's mean shape as asked (identity, rms 0, without alignment).
struct AlignedScan {
  Mesh mesh;
  Alignment alignment;
  double raw_size = 0;  // RMS distance of the vertices as read to their centroid (workflows/scan_screening.h)
};
AlignedScan read_aligned_scan(const ShapeCoder& model, const std::filesystem::path& file, AlignMode align);
// The same for a mesh in memory (`name` stands for the file in the errors).
AlignedScan align_scan(const ShapeCoder& model, Mesh mesh, const std::string& name, AlignMode align);

struct ScreeningReference;
class LoadedModel;
// Meshes in memory encoded as encode_scans encodes its files (without --skip-bad): each checked against the
// template and aligned (options.align), encoded into options.codes (options.with_sigma), screened; an
// outlier is an InputError naming it, with encode's message, unless options.allow_outliers. `names` stand
// for the files; `reference` is the screening reference of model.coder(options.codes).
struct EncodedMeshes {
  Eigen::MatrixXd codes, sigma;        // M x latent; sigma empty unless asked
  std::vector<std::string> screening;  // the codes CSV's screening column per mesh
};
EncodedMeshes encode_meshes(const LoadedModel& model, const ScreeningReference& reference, std::vector<Mesh> meshes,
                            const std::vector<std::string>& names, const EncodeOptions& options);
// A Dataset from files given on the command line (subject = file stem).
Dataset dataset_from_files(const std::vector<std::string>& files);

}  // namespace ledvae
