// `study manipulate`: direct manipulation (the paper's min over z_w of |S o G(z) - Y|^2).
// The user gives vertices and where they should go; only the codes of the region(s) that own them move
// (Adam, 50 iterations, lr 0.1 by default), one optimisation per region in model order when several are
// touched, each on its own vertices. Results: initial.ply and edited.ply (template colours), markers.ply
// (the targets as points), vertices.csv (per vertex: region, target, distance before and after),
// manipulation.png (with a display) and summary.json, with the edit's locality: the mean displacement
// of the edited regions' vertices against the other regions'.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "encoder/runtime.h"
#include "studies/study_output.h"

namespace ledvae {

struct ManipulationOptions {
  std::filesystem::path model_dir;
  // CSV: vertex (0-based) and either x,y,z (the target, model units, as meshes are written) or
  // dx,dy,dz (a move from the vertex's start position, in mm when the unit is known, else units).
  std::filesystem::path targets;
  std::filesystem::path codes;     // start from this subject's code (with `subject`); empty: the mean training code
  std::string subject;
  int iterations = 50;
  double learning_rate = 0.1;
  std::optional<double> mm_per_unit;
  std::filesystem::path out = "results/manipulate";
  int figure_size = 260;
  bool force = false;
  int threads = 0;
  Device device = Device::Cpu;
  std::string command_line;
};

struct ManipulationSummary {
  StudyHeader header;
  std::string model, start, unit;  // start: a subject, or "mean training code"
  double mm_per_unit = 1;
  int iterations = 0;
  double learning_rate = 0;
  std::vector<std::string> regions;  // optimised, in order
  int vertices = 0;
  double mean_distance_before = 0, mean_distance_after = 0, max_distance_after = 0;
  // Mean displacement over the edited regions' vertices, the other regions', and the vertices of no
  // region (contours of a model prepared without --include-contours, where regions meet).
  double mean_displacement_inside = 0, mean_displacement_outside = 0, mean_displacement_border = 0;
  double outside_to_inside = 0;
};
void to_json(nlohmann::json& j, const ManipulationSummary& s); void from_json(const nlohmann::json& j, ManipulationSummary& s);

using ManipulationResult = StudyResult<ManipulationSummary>;

ManipulationResult run_manipulation(const ManipulationOptions& options);

}  // namespace ledvae
