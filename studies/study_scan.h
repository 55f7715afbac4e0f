// One subject's scan as a study reads it: a mesh in the model's correspondence, read and aligned to the
// model's mean shape, or a raw scan registered into the correspondence first (its fit written into the
// study's folder under a prefix), with per region whether its registration can be vouched for.
#pragma once
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/geometry/alignment.h"
#include "studies/study_output.h"
#include "workflows/encode.h"
#include "workflows/register.h"

namespace ledvae {

class LoadedModel;
class ShapeCoder;

// Per region: whether the scan's registration can be trusted there; empty when not known.
using ScanReliability = std::map<std::string, bool>;

struct StudyScanRequest {
  std::filesystem::path file;
  std::string subject;                         // its id in registration_regions
  std::optional<RegisterOptions> registration; // a raw scan: registered first (model, threads and device from the study)
  std::filesystem::path registration_regions;  // register's regions.csv for a scan registered earlier (its subject's rows)
  std::optional<double> mm_per_unit;           // of the fit's distances; default the model's
  AlignMode align = AlignMode::None;           // of a mesh in correspondence
  std::string prefix;                          // of the files written: <prefix>registered.ply, <prefix>fit.ply, <prefix>scan.png, ...
};

// How closely a registration fitted its scan (lengths in mm, or model units): register's registration.csv
// measures of the scan the study registered itself.
struct RegistrationFit {
  double distance_median = 0, distance_p95 = 0, support_share = 0;
  std::string unit = "units";
  std::vector<std::string> warnings;  // poor fit
};
void to_json(nlohmann::json& j, const RegistrationFit& f); void from_json(const nlohmann::json& j, RegistrationFit& f);

struct StudyScan {
  AlignedScan scan;
  ScanReliability reliability;
  std::optional<RegistrationFit> fit;  // when the study registered the scan
};

// InputError for a scan that cannot be read or registered, or a registration_regions file without the
// subject's rows.
StudyScan read_study_scan(StudyOutput& out, const StudyScanRequest& request, const LoadedModel& model, const ShapeCoder& coder);

}  // namespace ledvae
