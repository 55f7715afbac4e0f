// Vertex normals as PyTorch Geometric's GenerateMeshNormals: face normal = unit((v1-v0) x (v2-v0)),
// vertex normal = unit(sum of incident unit face normals), no weighting; depends on face winding.
#pragma once
#include "analysis/geometry/mesh.h"

namespace ledvae {

// N x 3; a vertex in no face (or with cancelling normals) gets the zero vector.
Vertices vertex_normals(const Vertices& V, const Faces& F);

}  // namespace ledvae
