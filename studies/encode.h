// `ledvae encode`: scans -> codes CSV through a trained model, with validation, optional Procrustes
// alignment to the model's mean shape, and --skip-bad (rejected scans listed in rejected.csv).
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "analysis/dataset.h"

namespace ledvae {

struct EncodeOptions {
  std::filesystem::path model_dir;
  Dataset scans;
  std::filesystem::path out;          // codes.csv
  std::string align = "none";         // none | rigid | similarity
  bool with_sigma = false;
  bool skip_bad = false;
  std::filesystem::path template_file; // optional: the scans' template, checked against the model's
  std::string device = "cpu";
  int threads = 0;
};

struct EncodeReport {
  int encoded = 0, rejected = 0;
  double mean_residual_before = 0, mean_residual_after = 0;  // alignment RMS, raw units
  double seconds = 0;
};

EncodeReport encode_scans(const EncodeOptions& options);
// A Dataset from files given on the command line (subject = file stem).
Dataset dataset_from_files(const std::vector<std::string>& files);

}  // namespace ledvae
