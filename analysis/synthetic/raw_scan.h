// A mesh in template correspondence turned into what a 3D camera would write: re-meshed to its own
// topology (CGAL isotropic remeshing to about `vertices` vertices), noise along the normals, holes,
// a crop, a rigid motion with a scale, shuffled vertex and face order. Lengths are in mesh units.
// Deterministic for a seed; the truth stays the input mesh.
#pragma once
#include <Eigen/Core>
#include <cstdint>

#include "analysis/geometry/alignment.h"
#include "analysis/geometry/mesh.h"

namespace ledvae {

struct ScanSimulation {
  int vertices = 25000;            // target vertex count of the re-mesh; 0 keeps the input's topology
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

// Isotropic remeshing (CGAL Polygon Mesh Processing) to about `vertices` vertices.
Mesh remesh_isotropic(const Mesh& mesh, int vertices);

}  // namespace ledvae
