// A mesh in template correspondence turned into what a 3D camera would write: re-meshed to its own
// topology (CGAL isotropic remeshing to about `vertices` vertices), noise along the normals, holes,
// a crop, a rigid motion with a scale, shuffled vertex and face order. Lengths are in mesh units.
// Deterministic for a seed; the truth stays the input mesh.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "analysis/geometry/alignment.h"
#include "analysis/geometry/mesh.h"
#include "analysis/io/landmarks.h"

namespace ledvae {

struct ScanSimulation {
  int vertices = 25000;            // target vertex count of the re-mesh; 0 keeps the input's topology
  int views = 0;                   // cameras spread evenly on a sphere around the mesh: faces none of them
                                   // sees (the inside of the mouth, the backs of the eyeballs) are dropped;
                                   // 0 keeps every face
  double noise = 0;                // standard deviation of the displacement along the normal
  int holes = 0;                   // discs of faces removed around random vertices
  double hole_radius = 0;
  double crop_fraction = 0;        // share of the extent along crop_axis removed from its low end
  int crop_axis = 1;               // 0 x, 1 y, 2 z
  double remove_fraction = 0;      // share of the area removed as one patch (around a random vertex)
  Eigen::Vector3d rotation_degrees = Eigen::Vector3d::Zero();  // about x, then y, then z, about the centroid
  Eigen::RowVector3d translation = Eigen::RowVector3d::Zero();
  double scale = 1;
  bool shuffle = true;
  std::uint64_t seed = 1;
};

struct SimulatedScan {
  Mesh scan;
  Alignment motion;  // truth's frame -> the scan's frame (applied last)
};

SimulatedScan simulate_scan(const Mesh& truth, const ScanSimulation& options);

// The truth's landmark vertices moved as the scan was (scan.motion), each coordinate with Gaussian
// noise of standard deviation `noise` (its own random stream of `seed`).
ScanLandmarks landmarks_on_scan(const Mesh& truth, const Alignment& motion, const TemplateLandmarks& landmarks, double noise,
                                std::uint64_t seed);

// The faces of `mesh` that a camera at one of `views` positions evenly spread on a sphere around it
// (Fibonacci lattice, radius twice the bounding-box diagonal) sees: facing it at less than 84 degrees,
// with nothing in the line of sight. The outside is where the normals point (winding fixed by the
// sign of the enclosed volume).
std::vector<bool> visible_faces(const Mesh& mesh, int views);

// Isotropic remeshing (CGAL Polygon Mesh Processing) to about `vertices` vertices.
Mesh remesh_isotropic(const Mesh& mesh, int vertices);

}  // namespace ledvae
