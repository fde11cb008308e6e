// The periodic sector (docs/dem-engine.md, "Periodic sector"): the image pairs across its sides, merged
// into the half list at each rebuild, and the wrap of particles that leave it.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "engine.hpp"
#include "stockline/core/units.hpp"

namespace stockline::dem {

using detail::fmt;
using detail::kWallSlots;

namespace {

// The radius beyond which no particle is within `cut` of both sides of a sector of `alpha` (rad): at radius
// r the point farthest from both sides is on the bisector, r sin(alpha/2) from each (for alpha/2 >= 90 deg
// the nearest point of a side is the axis, r away).
double periodic_min_radius(double cut, double alpha) {
  return cut / std::sin(std::min(0.5 * alpha, 0.5 * std::numbers::pi));
}

}  // namespace

// Pairs across the periodic sides: particles within the largest cut-off of side 1 against the images
// (rotated by +alpha) of those within it of side 0. Merged into the rows of the half list, each row sorted
// by (partner, image), with pair_image holding the image of the partner.
void Simulation::Impl::add_periodic_pairs(const std::vector<Vec3>& pos) {
  const std::size_t n = p.size();
  const double ca = std::cos(periodic.angle), sa = std::sin(periodic.angle);
  const double cut = 2.0 * nl.grid.rmax + skin;
  auto dist0 = [&](const Vec3& x) { return x.x >= 0.0 ? x.y : std::hypot(x.x, x.y); };
  auto dist1 = [&](const Vec3& x) {
    const double u = x.x * ca + x.y * sa;
    return u >= 0.0 ? x.x * sa - x.y * ca : std::hypot(x.x, x.y);
  };
  std::vector<std::uint32_t> band0, band1;
  for (std::size_t i = 0; i < n; ++i) {
    const bool in0 = dist0(pos[i]) < cut, in1 = dist1(pos[i]) < cut;
    if (in0 && in1) {
      const double r = std::hypot(pos[i].x, pos[i].y);
      std::string msg =
          "periodic sector: particle id " + std::to_string(p.id[i]) + " at r = " + fmt(1e3 * r) +
          " mm, theta = " + fmt(core::rad_to_deg(std::atan2(pos[i].y, pos[i].x))) +
          " deg, z = " + fmt(1e3 * pos[i].z) + " mm is within the cut-off (" + fmt(1e3 * cut) +
          " mm) of both sides (" + fmt(1e3 * dist0(pos[i])) + " and " + fmt(1e3 * dist1(pos[i])) +
          " mm); keep particles beyond r = " + fmt(1e3 * periodic_min_radius(cut, periodic.angle)) +
          " mm from the axis (an inner wall at least that far out)";
      if (cut < r && 2.0 * std::asin(cut / r) <= std::numbers::pi)
        msg += " or, at this radius, a sector of at least " +
               fmt(core::rad_to_deg(2.0 * std::asin(cut / r))) + " deg";
      fail(RunStatus::kDiverged, msg);
      continue;
    }
    if (in0) band0.push_back(static_cast<std::uint32_t>(i));
    if (in1) band1.push_back(static_cast<std::uint32_t>(i));
  }
  struct Triple {
    std::uint32_t i, j;
    std::int8_t k;
  };
  std::vector<Triple> found;
  if (!band0.empty() && !band1.empty()) {
    // Images of band 0 sorted by a cell key of edge `cut`.
    auto cell = [cut](double v) { return static_cast<std::int64_t>(std::floor(v / cut)); };
    auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) {
      return ((x & 0x1FFFFF) << 42) | ((y & 0x1FFFFF) << 21) | (z & 0x1FFFFF);
    };
    std::vector<std::pair<std::int64_t, std::uint32_t>> img;
    img.reserve(band0.size());
    std::vector<Vec3> ipos(n);
    for (const std::uint32_t b : band0) {
      ipos[b] = periodic.rot(1, pos[b]);
      img.push_back({key(cell(ipos[b].x), cell(ipos[b].y), cell(ipos[b].z)), b});
    }
    std::sort(img.begin(), img.end());
    for (const std::uint32_t a : band1) {
      const Vec3 xa = pos[a];
      const std::int64_t cx = cell(xa.x), cy = cell(xa.y), cz = cell(xa.z);
      for (std::int64_t dz = -1; dz <= 1; ++dz)
        for (std::int64_t dy = -1; dy <= 1; ++dy)
          for (std::int64_t dx = -1; dx <= 1; ++dx) {
            const std::int64_t k = key(cx + dx, cy + dy, cz + dz);
            auto it = std::lower_bound(img.begin(), img.end(), std::pair<std::int64_t, std::uint32_t>{k, 0});
            for (; it != img.end() && it->first == k; ++it) {
              const std::uint32_t b = it->second;
              const double rr = p.radius[a] + p.radius[b] + skin;
              if (a == b || norm2(xa - ipos[b]) >= rr * rr) continue;
              // Active set: frozen-frozen pairs are not listed (their history is kept aside).
              if (active.on && (p.flags[a] & p.flags[b] & ParticleStore::kFrozen)) continue;
              if (a < b)
                found.push_back({a, b, 1});
              else
                found.push_back({b, a, -1});
            }
          }
    }
    std::sort(found.begin(), found.end(), [](const Triple& u, const Triple& v) {
      return u.i < v.i || (u.i == v.i && (u.j < v.j || (u.j == v.j && u.k < v.k)));
    });
  }
  // Merge into the rows.
  std::vector<std::uint32_t> rs2(n + 1, 0), nb2;
  std::vector<std::int8_t> im2;
  nb2.reserve(nl.nbr.size() + found.size());
  im2.reserve(nl.nbr.size() + found.size());
  std::size_t f = 0;
  for (std::size_t i = 0; i < n; ++i) {
    rs2[i] = static_cast<std::uint32_t>(nb2.size());
    std::uint32_t q = nl.row_start[i];
    const std::uint32_t qe = nl.row_start[i + 1];
    while (q < qe || (f < found.size() && found[f].i == i)) {
      const bool take_regular =
          q < qe && !(f < found.size() && found[f].i == i &&
                      (found[f].j < nl.nbr[q] || (found[f].j == nl.nbr[q] && found[f].k < 0)));
      if (take_regular) {
        nb2.push_back(nl.nbr[q++]);
        im2.push_back(0);
      } else {
        nb2.push_back(found[f].j);
        im2.push_back(found[f].k);
        ++f;
      }
    }
  }
  rs2[n] = static_cast<std::uint32_t>(nb2.size());
  nl.row_start.swap(rs2);
  nl.nbr.swap(nb2);
  nl.pair_image.swap(im2);
}

// Particles that left the sector re-enter through the other side: position, velocity and spin rotated by
// +-alpha, their wall and pair histories rotated with them and the pair images updated, so the contacts
// continue unchanged until the rebuild of this step sees the new geometry.
void Simulation::Impl::wrap_periodic() {
  const std::size_t n = p.size();
  const double a = periodic.angle, ca = std::cos(a), sa = std::sin(a);
  bool any = false;
  std::vector<std::int8_t> wrapped;                        // per particle, the rotation applied in this step
  for (std::size_t i = 0, m = moving_end(); i < m; ++i) {  // a frozen particle has not moved
    const Vec3 x = p.x[i];
    if (x.y >= 0.0 && x.x * sa - x.y * ca > 0.0) continue;  // inside the wedge
    if (!any) wrapped.assign(n, 0);
    any = true;
    double th = std::atan2(x.y, x.x);
    if (th < 0.0) th += 2.0 * std::numbers::pi;
    const int k = (th - a < 2.0 * std::numbers::pi - th) ? -1 : 1;
    wrapped[i] = static_cast<std::int8_t>(k);
    p.x[i] = periodic.rot(k, x);
    p.v[i] = periodic.rot(k, p.v[i]);
    p.w[i] = periodic.rot(k, p.w[i]);
    if (nl.x_ref.size() == n) nl.x_ref[i] = periodic.rot(k, nl.x_ref[i]);
  }
  if (!any) return;
  const bool list_ok = nl.valid && nl.row_start.size() == n + 1;
  detail::with_history(law, [&](auto& L) {
    using Law = typename std::decay_t<decltype(L)>::LawType;
    for (std::size_t i = 0; i < n; ++i) {
      const int k = wrapped[i];
      if (!k) continue;
      if (L.wall_key.size() == n * kWallSlots)
        for (int sl = 0; sl < kWallSlots; ++sl)
          if (L.wall_key[i * kWallSlots + sl])
            detail::rotate_state<Law>(L.wall_state[i * kWallSlots + sl], periodic, k);
      if (list_ok)
        for (std::uint32_t q = nl.row_start[i]; q < nl.row_start[i + 1]; ++q)
          if (nl.pair_active[q]) detail::rotate_state<Law>(L.pair_state[q], periodic, k);
    }
  });
  if (list_ok)
    for (std::size_t i = 0; i < n; ++i) {
      const int k = wrapped[i];
      if (!k) continue;
      for (std::uint32_t q = nl.row_start[i]; q < nl.row_start[i + 1]; ++q)
        nl.pair_image[q] = static_cast<std::int8_t>(nl.pair_image[q] + k);
      for (std::uint32_t c = nl.col_start[i]; c < nl.col_start[i + 1]; ++c)
        nl.pair_image[nl.col_pair[c]] = static_cast<std::int8_t>(nl.pair_image[nl.col_pair[c]] - k);
    }
  nl.needs_rebuild = true;
}

}  // namespace stockline::dem
