// Named landmarks. Template landmarks name vertices of the template (CSV name,vertex; vertex 0-based);
// scan landmarks are points in a raw scan's own frame (CSV name,x,y,z, or subject,name,x,y,z for many
// scans), in the scan's units. Names match case-sensitively.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "analysis/geometry/mesh.h"

#include "analysis/geometry/landmark_pairs.h"

namespace ledvae {

struct TemplateLandmarks {
  std::vector<std::string> names;
  std::vector<int> vertices;
};

struct ScanLandmarks {
  std::vector<std::string> names;
  Vertices points;  // one row per name
};

// InputError naming file and line for a missing column, a vertex that is not an integer in
// [0, vertex_count), a repeated or empty name, or no rows.
TemplateLandmarks read_template_landmarks(const std::filesystem::path& file, int vertex_count);
void write_template_landmarks(const std::filesystem::path& file, const TemplateLandmarks& landmarks);

// Keyed by subject; "" when the file has no subject column. InputError naming file and line for
// non-finite coordinates, a name repeated within a subject, or no rows. A file ending in .ljson is read
// as menpo's LJSON (read_ljson_landmarks) for one scan.
std::map<std::string, ScanLandmarks> read_scan_landmarks(const std::filesystem::path& file);

// menpo's LJSON landmarks (groups.<first group>.landmarks.points, N x [x, y, z]). 68 points labelled
// as menpo labels faces (chin, leye, reye, leyebrow, nose, reyebrow, mouth, listed by label) are named by
// their iBUG-68 numbers, ibug1 ... ibug68; 68 points without those labels by their position (iBUG order);
// any other count point1 ... pointN. InputError naming the file for bad JSON or 2D points.
ScanLandmarks read_ljson_landmarks(const std::filesystem::path& file);

// The part of the face an iBUG-68 landmark name (ibug1 ... ibug68) marks: jaw (1-17), brows (18-27),
// nose (28-36), eyes (37-48), mouth (49-68); "other" for any other name.
std::string ibug_landmark_group(const std::string& name);
void write_scan_landmarks(const std::filesystem::path& file, const std::string& subject, const ScanLandmarks& landmarks);

LandmarkPairs pair_landmarks(const TemplateLandmarks& on_template, const ScanLandmarks& on_scan);

}  // namespace ledvae
