#include "analysis/synthetic/phantom.h"

#include "analysis/geometry/graph.h"

#include <algorithm>
#include <cmath>
#include <Eigen/Geometry>
#include <string>

namespace ledvae {
namespace {

using Vec3 = Eigen::Vector3d;

double smoothstep(double edge0, double edge1, double x) {
  const double t = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// A feature on the head: a Gaussian in the tangent plane of its centre direction, with separate
// horizontal (sx) and vertical (sy) widths in radians.
struct Feature {
  Vec3 centre;
  double sx, sy, height;
  // Normalised squared distance of a direction from the centre (infinite on the far hemisphere).
  double distance2(const Vec3& d) const {
    const Vec3 c = centre.normalized();
    if (d.dot(c) <= 0) return 1e9;
    Vec3 up = Vec3::UnitY() - c * c.y();
    if (up.norm() < 1e-9) up = Vec3::UnitZ();
    up.normalize();
    const Vec3 side = up.cross(c);
    const double u = std::atan2(d.dot(side), d.dot(c)), v = std::atan2(d.dot(up), d.dot(c));
    return (u / sx) * (u / sx) + (v / sy) * (v / sy);
  }
  double bump(const Vec3& d) const { return height * std::exp(-0.5 * distance2(d)); }
};

struct Anatomy {
  Feature nose{{0, -0.06, 1}, 0.11, 0.21, 0.36};
  Feature eye_r{{-0.36, 0.14, 0.92}, 0.13, 0.09, -0.09};
  Feature eye_l{{0.36, 0.14, 0.92}, 0.13, 0.09, -0.09};
  Feature eyeball_r{{-0.36, 0.13, 0.92}, 0.06, 0.045, 0.05};
  Feature eyeball_l{{0.36, 0.13, 0.92}, 0.06, 0.045, 0.05};
  Feature brow{{0, 0.30, 0.95}, 0.45, 0.06, 0.04};
  Feature lips{{0, -0.42, 0.9}, 0.20, 0.08, 0.08};
  Feature mouth_slit{{0, -0.42, 0.9}, 0.16, 0.012, -0.05};
  Feature chin{{0, -0.64, 0.76}, 0.17, 0.10, 0.10};
  Feature cheek_r{{-0.50, -0.12, 0.82}, 0.15, 0.13, 0.05};
  Feature cheek_l{{0.50, -0.12, 0.82}, 0.15, 0.13, 0.05};
  Feature ear_r{{-1, 0.02, -0.08}, 0.10, 0.17, 0.22};
  Feature ear_l{{1, 0.02, -0.08}, 0.10, 0.17, 0.22};
};

Vec3 shape(const Vec3& d, const Anatomy& a) {
  // Ellipsoidal cranium, narrower at the jaw, with a tapered neck below.
  const double lower = smoothstep(0.05, -0.7, d.y());
  Vec3 p(0.78 * d.x() * (1 - 0.18 * lower * smoothstep(-0.3, 0.6, d.z())), 1.0 * d.y(), 0.92 * d.z());
  const double radial = 1 + a.nose.bump(d) + a.eye_r.bump(d) + a.eye_l.bump(d) + a.eyeball_r.bump(d) +
                        a.eyeball_l.bump(d) + a.brow.bump(d) + a.lips.bump(d) + a.mouth_slit.bump(d) +
                        a.chin.bump(d) + a.cheek_r.bump(d) + a.cheek_l.bump(d) + a.ear_r.bump(d) + a.ear_l.bump(d);
  p *= radial;
  const double neck = smoothstep(-0.55, -0.9, d.y());
  p.x() *= 1 - 0.38 * neck;
  p.z() = p.z() * (1 - 0.36 * neck) - 0.15 * neck;
  p.y() -= 0.35 * smoothstep(-0.7, -1.0, d.y());
  return p;
}

enum RegionId { Cranium, Forehead, Eyes, Nose, Cheeks, Mouth, Chin, Jaw, Ears, Temporal, Back, Neck, RegionCount };

int region_of(const Vec3& d, const Anatomy& a) {
  if (a.ear_r.distance2(d) < 4.0 || a.ear_l.distance2(d) < 4.0) return Ears;
  if (a.lips.distance2(d) < 4.5) return Mouth;
  if (a.chin.distance2(d) < 4.0) return Chin;
  if (d.y() < -0.72) return Neck;
  if (a.nose.distance2(d) < 4.0 && d.y() > -0.3) return Nose;
  if (a.eye_r.distance2(d) < 4.5 || a.eye_l.distance2(d) < 4.5) return Eyes;
  if (a.cheek_r.distance2(d) < 4.5 || a.cheek_l.distance2(d) < 4.5) return Cheeks;
  if (d.z() > 0.55 && d.y() > 0.2) return Forehead;
  if (d.y() < -0.3 && d.z() > -0.3) return Jaw;
  if (d.z() < -0.4) return Back;
  if (std::abs(d.x()) > 0.6 && d.y() < 0.55) return Temporal;
  return Cranium;
}

}  // namespace

Phantom make_phantom(int target_vertices) {
  const int n = std::max(8, static_cast<int>(std::lround(std::sqrt(std::max(0, target_vertices - 2) / 6.0))));
  const int side = n + 1;
  std::vector<int> index(static_cast<size_t>(side) * side * side, -1);
  auto id = [&](int i, int j, int k) -> int& { return index[(static_cast<size_t>(i) * side + j) * side + k]; };
  std::vector<Vec3> directions;
  auto vertex = [&](int i, int j, int k) {
    int& slot = id(i, j, k);
    if (slot < 0) {
      auto warp = [n](int t) { return std::tan(M_PI / 4 * (2.0 * t / n - 1.0)); };
      slot = static_cast<int>(directions.size());
      directions.push_back(Vec3(warp(i), warp(j), warp(k)).normalized());
    }
    return slot;
  };
  std::vector<Eigen::Vector3i> faces;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign = 0; sign < 2; ++sign) {
      const int u_axis = (axis + 1) % 3, v_axis = (axis + 2) % 3;  // e_u x e_v = +e_axis
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
          int corner[4];
          const int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
          for (int c = 0; c < 4; ++c) {
            int p[3];
            p[axis] = sign ? n : 0;
            p[u_axis] = a + du[c];
            p[v_axis] = b + dv[c];
            corner[c] = vertex(p[0], p[1], p[2]);
          }
          if (sign) {
            faces.emplace_back(corner[0], corner[1], corner[2]);
            faces.emplace_back(corner[0], corner[2], corner[3]);
          } else {
            faces.emplace_back(corner[0], corner[2], corner[1]);
            faces.emplace_back(corner[0], corner[3], corner[2]);
          }
        }
    }
  const Anatomy anatomy;
  Phantom phantom;
  phantom.palette = {{"cranium", {120, 100, 190}}, {"forehead", {144, 191, 193}}, {"eyes", {28, 80, 81}},
                     {"nose", {241, 107, 91}},     {"cheeks", {253, 230, 133}},  {"mouth", {229, 89, 131}},
                     {"chin", {243, 141, 155}},    {"jaw", {163, 77, 122}},      {"ears", {248, 161, 106}},
                     {"temporal", {164, 184, 207}}, {"back", {219, 203, 190}},   {"neck", {14, 77, 128}}};
  const auto count = static_cast<Eigen::Index>(directions.size());
  Mesh& mesh = phantom.mesh;
  mesh.V.resize(count, 3);
  mesh.C.resize(count, 4);
  for (Eigen::Index v = 0; v < count; ++v) {
    const Vec3& d = directions[static_cast<size_t>(v)];
    mesh.V.row(v) = shape(d, anatomy).transpose();
    const auto& rgb = phantom.palette[static_cast<size_t>(region_of(d, anatomy))].rgb;
    mesh.C.row(v) << rgb[0], rgb[1], rgb[2], 255;
  }
  mesh.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) mesh.F.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
  // At low resolution small regions can lose all their interior vertices; keep the palette true.
  const Segmentation kept = regions_from_colours(mesh.C, adjacency_from_edges(unique_edges(mesh.F), mesh.vertex_count()), false);
  std::vector<PaletteEntry> present;
  for (const PaletteEntry& e : phantom.palette) {
    bool found = false;
    for (const Region& r : kept.regions) found |= r.colour[0] == e.rgb[0] && r.colour[1] == e.rgb[1] && r.colour[2] == e.rgb[2];
    if (found) present.push_back(e);
    else phantom.too_small.push_back(e.name);
  }
  phantom.palette = present;
  return phantom;
}

}  // namespace ledvae
