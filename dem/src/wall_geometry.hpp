#pragma once
// Internal: particle-wall contact geometry in a wall's body frame.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "stockline/core/errors.hpp"
#include "stockline/dem/walls.hpp"

namespace stockline::dem::detail {

struct WallHit {
  Vec3 n;                     // body-frame unit normal from the wall to the particle centre
  Vec3 q;                     // body-frame contact point on the wall surface
  double overlap = 0.0;       // m
  std::uint64_t feature = 0;  // which face/edge/vertex/rim (history key within the wall)
};

inline constexpr int kMaxHitsPerWall = 8;

inline int plane_hits(const PlaneWall& w, const Vec3& x, double r, WallHit* out) {
  const double s = dot(x - w.point, w.normal);
  if (s >= r) return 0;
  out[0] = {w.normal, x - w.normal * s, r - s, 0};
  return 1;
}

inline Vec3 any_perpendicular(const Vec3& a) {
  const Vec3 t = std::abs(a.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  return normalized(cross(a, t));
}

inline int disk_hits(const DiskWall& w, const Vec3& x, double r, WallHit* out) {
  const Vec3 d = x - w.center;
  const double s = dot(d, w.normal);
  if (std::abs(s) >= r) return 0;
  Vec3 radial = d - w.normal * s;
  const double rho = norm(radial);
  if (rho <= w.radius) {
    const Vec3 n = s >= 0.0 ? w.normal : -w.normal;
    out[0] = {n, x - w.normal * s, r - std::abs(s), 0};
    return 1;
  }
  const Vec3 q = w.center + radial * (w.radius / rho);  // rim
  const Vec3 dq = x - q;
  const double dist2 = norm2(dq);
  if (dist2 >= r * r) return 0;
  const double dist = std::sqrt(dist2);
  out[0] = {dist > 0 ? dq * (1.0 / dist) : w.normal, q, r - dist, 1};
  return 1;
}

inline int frustum_hits(const FrustumWall& w, const Vec3& x, double r, WallHit* out) {
  const Vec3 d = x - w.base;
  const double a = dot(d, w.axis);
  if (a < -r || a > w.length + r) return 0;
  Vec3 radial = d - w.axis * a;
  double rho = norm(radial);
  const double rmax = std::max(w.radius0, w.radius1);
  if (rho > rmax + r) return 0;
  const Vec3 e_r = rho > 1e-300 ? radial * (1.0 / rho) : any_perpendicular(w.axis);
  // Generator segment in the (a, rho) half-plane from (0, r0) to (L, r1).
  const double sa = w.length, sr = w.radius1 - w.radius0;
  const double len = std::sqrt(sa * sa + sr * sr);
  const double ua = sa / len, ur = sr / len;
  const double u = (a - 0.0) * ua + (rho - w.radius0) * ur;
  if (u > 0.0 && u < len) {
    // Segment interior: two-sided shell; `inside` decides only when the centre is on the surface.
    const double na = -ur, nr = ua;  // 2D normal toward larger rho
    const double sd = (a - 0.0) * na + (rho - w.radius0) * nr;
    if (std::abs(sd) >= r) return 0;
    const double sign = sd > 0.0 ? 1.0 : (sd < 0.0 ? -1.0 : (w.inside ? -1.0 : 1.0));
    const Vec3 n2 = (w.axis * na + e_r * nr) * sign;
    const double qa = u * ua, qr = w.radius0 + u * ur;
    out[0] = {n2, w.base + w.axis * qa + e_r * qr, r - std::abs(sd), 0};
    return 1;
  }
  // Rim (edge circle) at one end.
  const bool top = u >= len;
  const double qa = top ? w.length : 0.0, qr = top ? w.radius1 : w.radius0;
  const Vec3 q = w.base + w.axis * qa + e_r * qr;
  const Vec3 dq = x - q;
  const double dist2 = norm2(dq);
  if (dist2 >= r * r) return 0;
  const double dist = std::sqrt(dist2);
  const Vec3 n = dist > 0 ? dq * (1.0 / dist) : (w.inside ? -e_r : e_r);
  out[0] = {n, q, r - dist, top ? 2u : 1u};
  return 1;
}

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5). region: 0 face,
// 1..3 edges ab, bc, ca, 4..6 vertices a, b, c.
inline Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, int& region) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) {
    region = 4;
    return a;
  }
  const Vec3 bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) {
    region = 5;
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    region = 1;
    return a + ab * (d1 / (d1 - d3));
  }
  const Vec3 cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) {
    region = 6;
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    region = 3;
    return a + ac * (d2 / (d2 - d6));
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    region = 2;
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  region = 0;
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Mesh with a uniform grid over its bounding box; each cell lists the triangles within `inflate` of it,
// so the cell of a particle centre lists every triangle a particle of radius <= inflate can touch.
class MeshAccel {
 public:
  MeshAccel() = default;
  MeshAccel(std::shared_ptr<const TriangleMesh> mesh, double inflate)
      : mesh_(std::move(mesh)), inflate_(inflate) {
    const TriangleMesh& m = *mesh_;
    lo_ = hi_ = m.vertices.empty() ? Vec3{} : m.vertices[0];
    double edge = 0.0;
    for (const auto& v : m.vertices) {
      lo_ = {std::min(lo_.x, v.x), std::min(lo_.y, v.y), std::min(lo_.z, v.z)};
      hi_ = {std::max(hi_.x, v.x), std::max(hi_.y, v.y), std::max(hi_.z, v.z)};
    }
    normals_.reserve(m.triangles.size());
    for (const auto& t : m.triangles) {
      normals_.push_back(
          normalized(cross(m.vertices[t[1]] - m.vertices[t[0]], m.vertices[t[2]] - m.vertices[t[0]])));
      edge += norm(m.vertices[t[1]] - m.vertices[t[0]]);
    }
    edge /= std::max<std::size_t>(1, m.triangles.size());
    lo_ -= Vec3{inflate, inflate, inflate};
    hi_ += Vec3{inflate, inflate, inflate};
    const Vec3 ext = hi_ - lo_;
    h_ = std::max({2.0 * inflate, 0.5 * edge, 1e-9});
    // Keep the grid to a reasonable number of cells.
    while ((ext.x / h_ + 1) * (ext.y / h_ + 1) * (ext.z / h_ + 1) > 4e6) h_ *= 1.5;
    nx_ = static_cast<int>(ext.x / h_) + 1;
    ny_ = static_cast<int>(ext.y / h_) + 1;
    nz_ = static_cast<int>(ext.z / h_) + 1;
    std::vector<std::vector<std::uint32_t>> cells(static_cast<std::size_t>(nx_) * ny_ * nz_);
    for (std::uint32_t k = 0; k < m.triangles.size(); ++k) {
      const auto& t = m.triangles[k];
      Vec3 tlo = m.vertices[t[0]], thi = tlo;
      for (int c = 1; c < 3; ++c) {
        const Vec3& v = m.vertices[t[c]];
        tlo = {std::min(tlo.x, v.x), std::min(tlo.y, v.y), std::min(tlo.z, v.z)};
        thi = {std::max(thi.x, v.x), std::max(thi.y, v.y), std::max(thi.z, v.z)};
      }
      const int x0 = ix(tlo.x - inflate, lo_.x, nx_), x1 = ix(thi.x + inflate, lo_.x, nx_);
      const int y0 = ix(tlo.y - inflate, lo_.y, ny_), y1 = ix(thi.y + inflate, lo_.y, ny_);
      const int z0 = ix(tlo.z - inflate, lo_.z, nz_), z1 = ix(thi.z + inflate, lo_.z, nz_);
      for (int z = z0; z <= z1; ++z)
        for (int y = y0; y <= y1; ++y)
          for (int x = x0; x <= x1; ++x)
            cells[(static_cast<std::size_t>(z) * ny_ + y) * nx_ + x].push_back(k);
    }
    start_.assign(cells.size() + 1, 0);
    for (std::size_t c = 0; c < cells.size(); ++c)
      start_[c + 1] = start_[c] + static_cast<std::uint32_t>(cells[c].size());
    items_.reserve(start_.back());
    for (auto& c : cells) items_.insert(items_.end(), c.begin(), c.end());
  }
  double inflate() const { return inflate_; }
  const TriangleMesh* mesh() const { return mesh_.get(); }

  int hits(const Vec3& x, double r, WallHit* out) const {
    if (x.x < lo_.x || x.y < lo_.y || x.z < lo_.z || x.x > hi_.x || x.y > hi_.y || x.z > hi_.z) return 0;
    const std::size_t c = (static_cast<std::size_t>(ix(x.z, lo_.z, nz_)) * ny_ + ix(x.y, lo_.y, ny_)) * nx_ +
                          ix(x.x, lo_.x, nx_);
    struct Cand {
      std::uint32_t tri;
      int region;
      Vec3 q;
      double d2;
    };
    Cand cand[32];
    int nc = 0;
    const TriangleMesh& m = *mesh_;
    for (std::uint32_t k = start_[c]; k < start_[c + 1]; ++k) {
      const std::uint32_t tri = items_[k];
      const auto& t = m.triangles[tri];
      int region = 0;
      const Vec3 q = closest_on_triangle(x, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], region);
      const double d2 = norm2(x - q);
      if (d2 < r * r && nc < 32) cand[nc++] = {tri, region, q, d2};
    }
    if (nc == 0) return 0;
    int nh = 0;
    std::uint32_t faces[32];
    int nf = 0;
    std::uint64_t edges[32];
    int ne = 0;
    auto has_vertex = [&](std::uint32_t tri, std::uint32_t v) {
      const auto& t = m.triangles[tri];
      return t[0] == v || t[1] == v || t[2] == v;
    };
    auto push = [&](const Cand& cd, std::uint64_t feature) {
      if (nh >= kMaxHitsPerWall) return;
      const double d = std::sqrt(cd.d2);
      Vec3 n = d > 0 ? (x - cd.q) * (1.0 / d) : normals_[cd.tri];
      out[nh++] = {n, cd.q, r - d, feature};
    };
    // Faces first: every face contact is real.
    for (int k = 0; k < nc; ++k)
      if (cand[k].region == 0) {
        faces[nf++] = cand[k].tri;
        push(cand[k], (0ull << 52) | cand[k].tri);
      }
    // Edges: once per edge, and not when a touched face owns the edge.
    for (int k = 0; k < nc; ++k) {
      const int rg = cand[k].region;
      if (rg < 1 || rg > 3) continue;
      const auto& t = m.triangles[cand[k].tri];
      std::uint32_t va = t[rg - 1], vb = t[rg % 3];
      if (va > vb) std::swap(va, vb);
      bool skip = false;
      for (int f = 0; f < nf && !skip; ++f) skip = has_vertex(faces[f], va) && has_vertex(faces[f], vb);
      const std::uint64_t key = (static_cast<std::uint64_t>(va) << 26) | vb;
      for (int e = 0; e < ne && !skip; ++e) skip = edges[e] == key;
      if (skip) continue;
      edges[ne++] = key;
      push(cand[k], (1ull << 52) | key);
    }
    // Vertices: once per vertex, and not when a touched face or edge owns it.
    std::uint32_t verts[32];
    int nv = 0;
    for (int k = 0; k < nc; ++k) {
      const int rg = cand[k].region;
      if (rg < 4) continue;
      const std::uint32_t v = m.triangles[cand[k].tri][rg - 4];
      bool skip = false;
      for (int f = 0; f < nf && !skip; ++f) skip = has_vertex(faces[f], v);
      for (int e = 0; e < ne && !skip; ++e)
        skip = (edges[e] >> 26) == v || (edges[e] & ((1ull << 26) - 1)) == v;
      for (int q = 0; q < nv && !skip; ++q) skip = verts[q] == v;
      if (skip) continue;
      verts[nv++] = v;
      push(cand[k], (2ull << 52) | v);
    }
    return nh;
  }

 private:
  int ix(double v, double lo, int n) const {
    const int i = static_cast<int>(std::floor((v - lo) / h_));
    return std::clamp(i, 0, n - 1);
  }
  std::shared_ptr<const TriangleMesh> mesh_;
  double inflate_ = 0.0;
  Vec3 lo_, hi_;
  double h_ = 1.0;
  int nx_ = 1, ny_ = 1, nz_ = 1;
  std::vector<std::uint32_t> start_, items_;
  std::vector<Vec3> normals_;
};

// ---- per wall type (docs/extending.md, "A wall type"): one prepare_shape and one shape_hits overload ----
// prepare_shape checks and normalises a shape when its wall is added (core::InputError naming the wall);
// shape_hits finds the contacts of a sphere (centre x in the body frame, radius r) with it.
inline void prepare_shape(PlaneWall& w, const std::string&) { w.normal = normalized(w.normal); }
inline void prepare_shape(DiskWall& w, const std::string&) { w.normal = normalized(w.normal); }
inline void prepare_shape(FrustumWall& w, const std::string& name) {
  w.axis = normalized(w.axis);
  if (!(w.length > 0.0)) throw core::InputError("add_wall '" + name + "': frustum length must be > 0");
}
inline void prepare_shape(std::shared_ptr<const TriangleMesh>& m, const std::string& name) {
  if (!m || m->triangles.empty()) throw core::InputError("add_wall '" + name + "': empty mesh");
}

inline int shape_hits(const PlaneWall& w, const MeshAccel*, const Vec3& x, double r, WallHit* out) {
  return plane_hits(w, x, r, out);
}
inline int shape_hits(const DiskWall& w, const MeshAccel*, const Vec3& x, double r, WallHit* out) {
  return disk_hits(w, x, r, out);
}
inline int shape_hits(const FrustumWall& w, const MeshAccel*, const Vec3& x, double r, WallHit* out) {
  return frustum_hits(w, x, r, out);
}
// A mesh is searched through its accelerator (the wall's MeshAccel, built when the wall is added).
inline int shape_hits(const std::shared_ptr<const TriangleMesh>&, const MeshAccel* accel, const Vec3& x,
                      double r, WallHit* out) {
  return accel->hits(x, r, out);
}

// The contacts of a sphere with a wall, dispatched on the shape variant's own index.
template <std::size_t I = 0>
[[gnu::always_inline]] inline int wall_hits(const WallShape& s, const MeshAccel* accel, const Vec3& x,
                                            double r, WallHit* out) {
  if constexpr (I + 1 < std::variant_size_v<WallShape>) {
    if (s.index() != I) return wall_hits<I + 1>(s, accel, x, r, out);
  }
  return shape_hits(*std::get_if<I>(&s), accel, x, r, out);
}

}  // namespace stockline::dem::detail
