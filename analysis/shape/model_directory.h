// The prepared part of a model directory: model.json (format version, template checksum, parameters,
// region table with latent slices) and the arrays as .npy — normalisation mean.npy/std.npy (N x 3,
// float64), normals.npy, and per region local_eigenbases/<name>/ with vertices.npy (int64), basis.npy
// (N_w x kappa), mean.npy, scale.npy and eigenvalues.npy (kappa), selected.npy; and the pooling
// hierarchy in hierarchy/: level_<l>.ply meshes, down_<l>.npy (kept indices), up_<l>_indices.npy
// (nnz x 2 int64 row, column) with up_<l>_values.npy, spirals_<l>.npy.
#pragma once
#include <filesystem>
#include <optional>
#include <utility>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/shape/coordinate_cache.h"
#include "analysis/shape/dataset.h"
#include "analysis/geometry/alignment.h"
#include "analysis/geometry/hierarchy.h"
#include "analysis/geometry/spirals.h"
#include "analysis/shape/local_eigenprojection.h"
#include "analysis/shape/template.h"

namespace ledvae {

constexpr int kModelFormatVersion = 2;  // 2: parameters.signed_distance, <region>/channels.npy

// The subjects of one split part, in split.csv order, with their rows in coordinates.npy.
struct SplitSubjects {
  std::vector<std::string> names;
  std::vector<std::string> files;
  std::vector<long long> cache_rows;
};

// Every file name of the model directory format, and the readers of its small files. Nothing else
// spells a name of the format. Paths are absolute or relative as the root was given.
class ModelDirectory {
 public:
  ModelDirectory(std::filesystem::path root) : root_(std::move(root)) {}  // NOLINT(google-explicit-constructor): a path names a model directory
  const std::filesystem::path& root() const { return root_; }

  std::filesystem::path manifest_file() const { return root_ / "model.json"; }
  std::filesystem::path split_file() const { return root_ / "split.csv"; }
  std::filesystem::path coordinates_file() const { return root_ / "coordinates.npy"; }
  std::filesystem::path mean_file() const { return root_ / "mean.npy"; }
  std::filesystem::path std_file() const { return root_ / "std.npy"; }
  std::filesystem::path normals_file() const { return root_ / "normals.npy"; }
  // Named template vertices (prepare --template-landmarks; name,vertex), for registration's pose.
  std::filesystem::path landmarks_file() const { return root_ / "template_landmarks.csv"; }
  std::filesystem::path local_basis_folder(const std::string& region) const { return root_ / "local_eigenbases" / region; }
  std::filesystem::path hierarchy_folder() const { return root_ / "hierarchy"; }
  // template.<ext of the source template> (a byte copy).
  static std::string template_name(const std::filesystem::path& source_template);
  std::filesystem::path template_file() const;  // from the manifest
  std::filesystem::path weights_file() const { return root_ / weights_name(); }
  std::filesystem::path train_log_file() const { return root_ / train_log_name(); }
  std::filesystem::path checkpoint_folder() const { return root_ / "checkpoint"; }
  // Inside a checkpoint folder (staged or committed): weights, optimiser state, state.json.
  static std::filesystem::path checkpoint_weights(const std::filesystem::path& checkpoint) { return checkpoint / "network.pt"; }
  static std::filesystem::path checkpoint_optimiser(const std::filesystem::path& checkpoint) { return checkpoint / "optimizer.pt"; }
  // A GAN's: optimizer.pt is the generator's, this the discriminator's or critic's.
  static std::filesystem::path checkpoint_critic_optimiser(const std::filesystem::path& checkpoint) { return checkpoint / "critic_optimizer.pt"; }
  // The best validation epoch's weights so far (early stopping), for a resumed run.
  static std::filesystem::path checkpoint_best_weights(const std::filesystem::path& checkpoint) { return checkpoint / "best_network.pt"; }
  static std::filesystem::path checkpoint_state(const std::filesystem::path& checkpoint) { return checkpoint / "state.json"; }
  // A linear shape model (train --arch pca | pca-bundle) in place of network.pt: linear_model/ with
  // basis.npy (3N x L), variances.npy (L), mean.npy (N x 3), column_regions.npy (L int64, -1 global).
  std::filesystem::path linear_model_folder() const { return root_ / linear_model_name(); }
  // A network (network.pt) or a linear shape model (linear_model/, train --arch pca | pca-bundle) is there.
  bool is_trained() const { return std::filesystem::exists(weights_file()) || std::filesystem::exists(linear_model_folder()); }
  static const char* linear_model_name() { return "linear_model"; }
  static std::filesystem::path linear_basis(const std::filesystem::path& folder) { return folder / "basis.npy"; }
  static std::filesystem::path linear_variances(const std::filesystem::path& folder) { return folder / "variances.npy"; }
  static std::filesystem::path linear_mean(const std::filesystem::path& folder) { return folder / "mean.npy"; }
  static std::filesystem::path linear_column_regions(const std::filesystem::path& folder) { return folder / "column_regions.npy"; }
  static const char* weights_name() { return "network.pt"; }
  static const char* train_log_name() { return "train_log.csv"; }

  bool exists() const;  // has a model.json
  // model.json, checked (format, version); InputError naming the file otherwise.
  nlohmann::json read_manifest() const;
  void write_manifest(const nlohmann::json& manifest) const;  // atomically
  // Part "train", "val", "test", or "all"; InputError naming split.csv when it is malformed.
  SplitSubjects split(const std::string& part) const;
  // split.csv: subject, file (relative to the dataset's source), part ("train", "val", "test") per entry.
  void write_split(const Dataset& dataset, const std::vector<std::string>& parts) const;

 private:
  std::filesystem::path root_;
};

struct PreparedModel {
  nlohmann::json manifest;                  // model.json
  Vertices mean, std, normals;
  std::vector<std::string> region_names;
  std::vector<LocalEigenbasis> local_bases;  // <region>/channels.npy only for a multi-channel field
  SignedDistance signed_distance = SignedDistance::Norm;  // parameters.signed_distance; absent = norm (format 1)
  Hierarchy hierarchy;                      // hierarchy/level_<l>.ply, down_<l>.npy, up_<l>_*.npy
  std::vector<Spirals> spirals;             // hierarchy/spirals_<l>.npy (int64, N_l x L), levels 0..L-1
};

// What model.json says of the directory's layout, each field checked for its type and, where it names a
// file or folder, for staying inside the directory: InputError naming model.json and the field otherwise.
struct ManifestLayout {
  SignedDistance signed_distance = SignedDistance::Norm;  // parameters.signed_distance; absent = norm (format 1)
  std::vector<std::string> regions;                       // regions[].name, each a folder of local_eigenbases/
  int levels = 0;                                         // hierarchy.levels
  std::string template_file;                              // template.file, relative to the directory
};
ManifestLayout read_manifest_layout(const nlohmann::json& manifest, const std::filesystem::path& manifest_file);

// Writes the arrays and model.json into `folder` (which must exist); each file atomically.
void write_prepared_model(const ModelDirectory& folder, const PreparedModel& model);
// Reads and checks a model directory; InputError naming the file for anything missing or malformed.
PreparedModel read_prepared_model(const ModelDirectory& folder);
std::string write_json_text(const nlohmann::json& j);
// The SHA-256 of the model's template file; InputError naming the file when it differs from model.json's
// (the template was changed after prepare).
std::string verified_template_sha256(const ModelDirectory& folder, const nlohmann::json& manifest);

// How scans are aligned before encoding when the user does not say: rigid for a model whose training
// meshes were Procrustes-aligned (parameters.align_training), none otherwise.
AlignMode model_alignment(const nlohmann::json& manifest);
// An --align value: "model" (nothing: what the model was prepared with), "none", "rigid" or "similarity".
std::optional<AlignMode> parse_align_option(const std::string& text);
// The alignment asked for, or the model's (model_alignment) when none was.
AlignMode resolve_alignment(const std::optional<AlignMode>& asked, const nlohmann::json& manifest);

// Millimetres per model unit: `given` if set, else model.json's parameters.mm_per_unit (prepare
// --mm-per-unit); UsageError naming --mm-per-unit when neither is known or the value is not positive.
double resolve_mm_per_unit(std::optional<double> given, const nlohmann::json& manifest, const std::string& model);

// The unit distances reach users in: millimetres when `given` or the model knows its unit, else the
// model's own units (scale 1, named "units"). UsageError for a given value that is not positive.
struct DistanceUnit {
  double mm_per_unit = 1;
  std::string name = "units";
  bool known() const { return name == "mm"; }
  std::string titled(const std::string& what) const { return what + " (" + name + ")"; }  // "distance (mm)"
};
DistanceUnit distance_unit(std::optional<double> given, const nlohmann::json& manifest, const std::string& model);

}  // namespace ledvae
