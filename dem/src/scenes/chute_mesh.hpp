#pragma once
// The rotating chute as a triangle mesh (feed.mode = "chute"): a flat trough floor of the chute's length and
// width with two side walls, hanging from the pivot on the furnace axis at inclination a from the vertical
// (body frame: azimuth 0, i.e. the chute points along +x). The floor lies at offset e below the line from the
// pivot, so the tip is where core::Chute puts it (tip_radius_m, tip_z_m).
#include <memory>

#include "stockline/dem/scenes/chute_model.hpp"
#include "stockline/dem/walls.hpp"

namespace stockline::dem::scenes::detail {

inline std::shared_ptr<const TriangleMesh> chute_mesh(const ChuteGeometry& g) {
  auto mesh = std::make_shared<TriangleMesh>();
  mesh->name = "chute";
  const double sa = std::sin(g.inclination_rad), ca = std::cos(g.inclination_rad);
  const Vec3 pivot{0, 0, g.pivot_z_m};
  const Vec3 d{sa, 0, -ca}, n{ca, 0, sa}, y{0, 1, 0};
  const double hw = 0.5 * g.width_m;
  // The floor starts one half-width behind the pivot so the feed lands on it.
  const Vec3 a0 = pivot - d * hw - n * g.floor_offset_m, a1 = pivot + d * g.length_m - n * g.floor_offset_m;
  auto quad = [&](const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3) {
    mesh->add_triangle(p0, p1, p2);
    mesh->add_triangle(p0, p2, p3);
  };
  quad(a0 - y * hw, a1 - y * hw, a1 + y * hw, a0 + y * hw);
  const Vec3 up = n * g.side_height_m;
  quad(a0 - y * hw, a1 - y * hw, a1 - y * hw + up, a0 - y * hw + up);
  quad(a0 + y * hw, a1 + y * hw, a1 + y * hw + up, a0 + y * hw + up);
  return mesh;
}

}  // namespace stockline::dem::scenes::detail
