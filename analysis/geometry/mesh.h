// A triangle mesh in vertex correspondence: V is N x 3 (double), F is M x 3 (int, counter-clockwise
// as stored in the file), optional per-vertex RGBA colours (N x 4, uchar). Vertex order is identity.
#pragma once
#include <Eigen/Core>
#include <cstdint>

namespace ledvae {

using Vertices = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Faces = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Colours = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 4, Eigen::RowMajor>;

struct Mesh {
  Vertices V;
  Faces F;
  Colours C;  // empty (0 rows) when the file has no colours

  int vertex_count() const { return static_cast<int>(V.rows()); }
  int face_count() const { return static_cast<int>(F.rows()); }
  bool has_colours() const { return C.rows() == V.rows() && V.rows() > 0; }
};

}  // namespace ledvae
