// `ledvae prepare`: template + dataset -> model directory (normalisation, split, local eigenbases).
#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "analysis/shape/dataset.h"
#include "analysis/shape/local_eigenprojection.h"
#include "analysis/shape/template.h"

namespace ledvae {

struct PrepareOptions {
  std::filesystem::path template_file;
  TemplateOptions template_options;
  std::filesystem::path data_folder;   // one of these two
  std::filesystem::path subjects_csv;
  std::filesystem::path out;
  int eigen_k = 50;
  ComponentSelection selection;
  std::optional<double> mm_per_unit;
  // The per-coordinate std that standardises the network's input is floored at this fraction of its
  // median (0: the reference's plain per-vertex std, floored at 1e-8 only).
  double std_floor_fraction = 0.25;  // recorded as parameters.mm_per_unit when known
  SignedDistance signed_distance = SignedDistance::Xyz;  // chosen by the measurements in the README
  SplitPercentages split;
  std::vector<int> sampling = {4, 4, 4, 4};  // pooling factor per hierarchy level
  int spiral_length = 9;
  int dilation = 1;
  // Generalised Procrustes alignment (rigid) of the training meshes before anything is computed, every
  // mesh of the cache aligned to its mean; recorded as parameters.align_training = "procrustes", and
  // then every scan encoded or registered with this model is rigidly aligned to the mean the same way.
  // Not the default: measured (scripts/training_frame_benchmark.sh, README), it is worth a 6x smaller
  // reconstruction error when the training meshes come in their cameras' poses, but costs when they
  // already share a frame (3.6x larger reconstruction error there).
  bool align_training = false;
  // Optional CSV name,vertex of template landmarks, copied into the model for `register --landmarks`.
  std::filesystem::path template_landmarks;
  bool force = false;
  int threads = 0;  // 0 = all cores
  std::string command_line;
};

struct RegionSummary {
  std::string name;
  int vertices = 0, components = 0, eigen_k = 0;
  bool clamped = false;
  std::vector<int> selected;
  std::vector<double> eigenvalues;
  double share_of_k = 0;      // selected variance / variance of all K projections
  double share_of_region = 0; // selected variance / total signed-distance variance of the region
};

struct PrepareReport {
  int procrustes_iterations = 0;  // --align-training procrustes: GPA iterations used
  int subjects = 0, train = 0, val = 0, test = 0;
  double eigen_seconds = 0, read_seconds = 0, fit_seconds = 0, hierarchy_seconds = 0, total_seconds = 0;
  std::vector<int> level_vertices;  // template, then each coarser level
  std::vector<RegionSummary> regions;
};

// UsageError naming the option for a value out of range (prepare_model checks it first).
void check_prepare_options(const PrepareOptions& options);
PrepareReport prepare_model(const PrepareOptions& options);
std::string format_prepare_summary(const PrepareReport& report);

}  // namespace ledvae
