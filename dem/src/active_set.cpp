// The active set (docs/dem-engine.md, "Active set"): particles at rest and away from moving ones are frozen
// (ParticleStore::kFrozen): not integrated, their pairs among themselves neither listed nor evaluated, while
// active particles touch them as static neighbours. Frozen-frozen contact history is set aside here at each
// rebuild and returned when one of the two wakes. Every loop is serial or writes per particle, so the frozen
// set does not depend on the thread count beyond what the forces themselves do.
#include <algorithm>
#include <cmath>
#include <limits>

#include "engine.hpp"
#include "wall_geometry.hpp"

namespace stockline::dem {

namespace {
inline bool frozen(const ParticleStore& p, std::size_t i) {
  return (p.flags[i] & ParticleStore::kFrozen) != 0;
}
}  // namespace

void Simulation::Impl::set_wake_force() {
  const std::size_t n = p.size();
  double m_max = 0.0;
  std::size_t nf = 0;
  for (std::size_t i = 0; i < n; ++i) {
    m_max = std::max(m_max, p.mass[i]);
    nf += frozen(p, i);
  }
  const double f = settings.active_set.wake_force_ratio * m_max * norm(settings.gravity);
  active.wake_force2 = f * f;
  active.frozen = nf;
  active.wake_mark.assign(n, 0);
  active.wake_pending = false;
}

// At a rebuild, after compaction (indices valid) and before the history is carried into the new list:
// frozen-frozen pairs are not listed, so their history goes to (or stays in) frozen_carried; pairs set
// aside earlier of which one particle woke go back to the carried history (the new list holds them).
// History of removed particles is dropped.
void Simulation::Impl::sort_frozen_history() {
  detail::with_history(law, [&](auto& L) {
    if (active.frozen == 0 && L.frozen_carried.empty()) return;
    nl.map_ids(p.id);
    auto index = [&](std::uint64_t id) { return nl.index_of(id, p.id); };
    // 0: dropped, 1: both frozen, 2: listed (at least one active)
    auto where = [&](const auto& e) {
      const std::int64_t a = index(e.first.a), b = index(e.first.b);
      if (a < 0 || b < 0) return 0;
      return frozen(p, static_cast<std::size_t>(a)) && frozen(p, static_cast<std::size_t>(b)) ? 1 : 2;
    };
    auto& fc = L.frozen_carried;
    std::vector<typename std::decay_t<decltype(L)>::Carried> to_list;
    // Pairs set aside earlier: unless a particle woke or was removed since the last sort, both of every
    // such pair are still frozen and the pair stays aside (the same list as looking at each).
    if (active.wakes != active.wakes_at_sort || removed != active.removed_at_sort) {
      std::size_t m = 0;
      for (std::size_t k = 0; k < fc.size(); ++k) {
        const int w = where(fc[k]);
        if (w == 1)
          fc[m++] = fc[k];
        else if (w == 2)
          to_list.push_back(fc[k]);
      }
      fc.resize(m);
    }
    std::size_t m = 0;
    for (std::size_t k = 0; k < L.carried.size(); ++k) {
      if (where(L.carried[k]) == 1)
        fc.push_back(L.carried[k]);
      else
        L.carried[m++] = L.carried[k];
    }
    L.carried.resize(m);
    L.carried.insert(L.carried.end(), to_list.begin(), to_list.end());
  });
  active.wakes_at_sort = active.wakes;
  active.removed_at_sort = removed;
}

void Simulation::Impl::set_moving_end() {
  std::size_t e = p.size();
  const bool rows = nl.row_start.size() == p.size() + 1;
  while (e > 0 && frozen(p, e - 1) && rows && nl.row_start[e] == nl.row_start[e - 1]) --e;
  active.rows_end = e;
  while (e > 0 && frozen(p, e - 1)) --e;
  active.end = e;
  active.end_of_size = p.size();
}

// The depth rule (ActiveSetSettings::wake_depth_m): columns in x-y over the frozen particles' footprint, as
// wide as two of the largest frozen particles (so that every column of a bed holds a particle of its top
// layer; one diameter left columns whose top was a particle of a lower layer); in each the top (z + r) of the
// frozen particles and of the active ones slower than the wake speed (a falling stream and a fast flowing
// layer are left out, so the surface is that of the bed under them; active particles beyond the footprint
// too). A frozen particle is deep when its top lies more than the depth below the lowest top of its own and
// the 8 neighbouring columns (empty columns, beyond the bed's edge or outside a sector, left out). The frozen
// tops are a function of the frozen particles alone, which do not move, so keeping them until the frozen set
// changes or the list is rebuilt gives the same numbers as computing them at each use (and a restart computes
// them afresh).
bool Simulation::Impl::prepare_depth() {
  const double depth = settings.active_set.wake_depth_m;
  if (!(depth > 0.0) || active.frozen == 0) return false;
  detail::ActiveSet::Columns& c = active.columns;
  const std::size_t n = p.size();
  if (!c.valid || c.freezes != active.freezes || c.wakes != active.wakes || c.removed != removed) {
    double rmax = 0.0, xlo = 0.0, xhi = 0.0, ylo = 0.0, yhi = 0.0;
    bool any = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (!frozen(p, i)) continue;
      const Vec3& x = p.x[i];
      if (!any) xlo = xhi = x.x, ylo = yhi = x.y, any = true;
      rmax = std::max(rmax, p.radius[i]);
      xlo = std::min(xlo, x.x), xhi = std::max(xhi, x.x), ylo = std::min(ylo, x.y), yhi = std::max(yhi, x.y);
    }
    double e = rmax > 0.0 ? 4.0 * rmax : 1.0;
    auto count = [&](double h) { return ((xhi - xlo) / h + 1.0) * ((yhi - ylo) / h + 1.0); };
    while (count(e) > std::max(4.0 * static_cast<double>(active.frozen), 64.0)) e *= 1.25;
    c.xlo = xlo, c.ylo = ylo, c.edge = e;
    c.nx = static_cast<int>((xhi - xlo) / e) + 1, c.ny = static_cast<int>((yhi - ylo) / e) + 1;
    c.frozen_top.assign(static_cast<std::size_t>(c.nx) * c.ny, -std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < n; ++i) {
      if (!frozen(p, i)) continue;
      const int x = std::min(c.nx - 1, static_cast<int>((p.x[i].x - xlo) / e));
      const int y = std::min(c.ny - 1, static_cast<int>((p.x[i].y - ylo) / e));
      double& t = c.frozen_top[static_cast<std::size_t>(y) * c.nx + x];
      t = std::max(t, p.x[i].z + p.radius[i]);
    }
    c.valid = true;
    c.freezes = active.freezes, c.wakes = active.wakes, c.removed = removed;
  }
  c.top = c.frozen_top;
  const double slow2 = settings.active_set.wake_speed_m_per_s * settings.active_set.wake_speed_m_per_s;
  for (std::size_t i = 0, m = moving_end(); i < m; ++i) {
    if (frozen(p, i) || !(norm2(p.v[i]) < slow2)) continue;
    const double fx = (p.x[i].x - c.xlo) / c.edge, fy = (p.x[i].y - c.ylo) / c.edge;
    if (!(fx >= 0.0 && fy >= 0.0)) continue;
    const auto x = static_cast<std::size_t>(fx), y = static_cast<std::size_t>(fy);
    if (x >= static_cast<std::size_t>(c.nx) || y >= static_cast<std::size_t>(c.ny)) continue;
    double& t = c.top[y * c.nx + x];
    t = std::max(t, p.x[i].z + p.radius[i]);
  }
  return true;
}

bool Simulation::Impl::deep(std::size_t i) const {
  if (!frozen(p, i)) return false;
  const detail::ActiveSet::Columns& c = active.columns;
  const int x = std::min(c.nx - 1, static_cast<int>((p.x[i].x - c.xlo) / c.edge));
  const int y = std::min(c.ny - 1, static_cast<int>((p.x[i].y - c.ylo) / c.edge));
  double lowest = std::numeric_limits<double>::infinity();
  for (int yy = std::max(0, y - 1); yy <= std::min(c.ny - 1, y + 1); ++yy)
    for (int xx = std::max(0, x - 1); xx <= std::min(c.nx - 1, x + 1); ++xx) {
      const double t = c.top[static_cast<std::size_t>(yy) * c.nx + xx];
      if (t != -std::numeric_limits<double>::infinity()) lowest = std::min(lowest, t);
    }
  return p.x[i].z + p.radius[i] < lowest - settings.active_set.wake_depth_m;
}

// Every step (cheap unless a check is due): per-particle state follows insertions; every `every_steps`
// steps the rest timers advance, frozen particles next to fast active ones or touched by a moving wall
// wake, and particles at rest long enough freeze.
void Simulation::Impl::update_active_set() {
  const ActiveSetSettings& as = settings.active_set;
  const std::size_t n = p.size();
  active.rest_s.resize(n, 0.0);  // inserted particles start with no rest time
  if (steps % as.every_steps != 0) return;
  const double tick = as.every_steps * dt;
  const double rest2 = as.rest_speed_m_per_s * as.rest_speed_m_per_s;
  const double fast2 = as.wake_speed_m_per_s * as.wake_speed_m_per_s;
  std::vector<std::uint8_t> moving(n, 0), to_wake(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (frozen(p, i)) continue;
    const double r = p.radius[i];
    moving[i] = norm2(p.v[i]) >= rest2;
    // Spin counts only when its surface speed |w| r reaches the wake speed: a particle that does not
    // translate but twists about its contact normal (EPSD does not resist twisting, so that spin does not
    // decay) moves nothing and may freeze (its spin is removed with its velocity).
    const bool calm = !moving[i] && norm2(p.w[i]) * r * r < fast2;
    active.rest_s[i] = calm ? active.rest_s[i] + tick : 0.0;
  }
  // Listed pairs: a fast active partner wakes a frozen particle (unless it lies too deep, prepare_depth); a
  // moving active partner resets the timer.
  const bool depth = prepare_depth();
  const std::size_t nlist = nl.valid && !nl.row_start.empty() ? nl.row_start.size() - 1 : 0;
  for (std::size_t i = 0; i < std::min(nlist, n); ++i)
    for (std::uint32_t q = nl.row_start[i]; q < nl.row_start[i + 1]; ++q) {
      const std::uint32_t j = nl.nbr[q];
      if (j >= n) continue;
      const bool fi = frozen(p, i), fj = frozen(p, j);
      if (fi != fj) {
        const std::size_t a = fi ? j : i, f = fi ? i : j;
        if (norm2(p.v[a]) > fast2 && !(depth && deep(f))) to_wake[f] = 1;
      } else if (!fi) {
        if (moving[j]) active.rest_s[i] = 0.0;
        if (moving[i]) active.rest_s[j] = 0.0;
      }
    }
  // Moving walls in contact with a frozen particle wake it (poses of the last force evaluation).
  detail::WallHit hits[detail::kMaxHitsPerWall];
  for (const detail::WallRuntime& wr : walls) {
    if (!wr.enabled || !wr.moving) continue;
    for (std::size_t i = 0; i < n; ++i) {
      if (!frozen(p, i) || to_wake[i]) continue;
      const Vec3 xb = wr.identity ? p.x[i] : wr.rot_t * (p.x[i] - wr.pose.shift);
      if (detail::wall_hits(wr.spec.shape, wr.accel.get(), xb, p.radius[i], hits) > 0) to_wake[i] = 1;
    }
  }
  bool changed = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (frozen(p, i)) {
      if (!to_wake[i]) continue;
      wake(i);
      changed = true;
    } else if (active.rest_s[i] >= as.rest_time_s && !(p.flags[i] & ParticleStore::kRemove)) {
      p.flags[i] |= ParticleStore::kFrozen;
      p.v[i] = Vec3{};
      p.w[i] = Vec3{};
      ++active.frozen;
      ++active.freezes;
      changed = true;
    }
  }
  if (changed) {
    nl.needs_rebuild = true;
    health.input_since_check = true;
  }
}

// Pass 2 of the force kernel marked frozen particles whose active partners pushed them harder than the
// threshold: they move from the next step on (their list rows are rebuilt then).
void Simulation::Impl::apply_wakes() {
  active.wake_pending = false;
  const std::size_t n = std::min(p.size(), active.wake_mark.size());
  const bool depth = prepare_depth();
  // Pass 2 marks only the particles it visits: with a frozen tail, [0, pass_end) and the tail's listed
  // particles (ascending, so the order of the wakes is the same as that of a scan of all).
  const bool tail = frozen_tail_valid();
  const std::size_t head = tail ? std::min(n, part.tail_from) : n;
  const std::size_t nt = tail ? part.tail_touched.size() : 0;
  for (std::size_t k = 0; k < head + nt; ++k) {
    const std::size_t i = k < head ? k : part.tail_touched[k - head];
    if (i >= n || !active.wake_mark[i]) continue;
    active.wake_mark[i] = 0;
    if (!frozen(p, i) || (depth && deep(i))) continue;
    wake(i);
  }
}

void Simulation::Impl::wake(std::size_t i) {
  p.flags[i] &= static_cast<std::uint8_t>(~ParticleStore::kFrozen);
  if (i < active.rest_s.size()) active.rest_s[i] = 0.0;
  --active.frozen;
  ++active.wakes;
  active.end = std::max(active.end, i + 1);
  nl.needs_rebuild = true;
  health.input_since_check = true;
}

// A frozen particle stands in for a rigid obstacle, which holds while its contacts keep about the overlap of
// a static load (at most 0.05 of the smaller radius in the settled charging beds measured). A heavy active
// particle pressed onto a small frozen one compresses that contact as against a wall (the effective mass is
// the heavy particle's, not the pair's reduced mass): in CA-4 a 2.3 mm particle overlapped a frozen 0.6 mm
// one, 3 mm under the surface, by 0.30 of its radius, the health limit. So any frozen particle that an
// active partner overlaps by more than wake_overlap_ratio of the smaller radius wakes, whatever its depth.
// Cold path: called after a force pass whose largest overlap (any contact) exceeds the ratio; a serial scan
// of the listed pairs, waking in index order (deterministic).
void Simulation::Impl::wake_overlapped() {
  if (active.frozen == 0) return;
  const double lim = settings.active_set.wake_overlap_ratio;
  std::vector<std::size_t> woken;
  for_each_listed_pair([&](std::size_t i, std::size_t j, const Vec3& xj, int) {
    if (frozen(p, i) == frozen(p, j)) return;
    const double ri = p.radius[i], rj = p.radius[j];
    if (ri + rj - norm(p.x[i] - xj) > lim * std::min(ri, rj)) woken.push_back(frozen(p, i) ? i : j);
  });
  std::sort(woken.begin(), woken.end());
  for (const std::size_t i : woken)
    if (frozen(p, i)) wake(i);  // a particle listed twice wakes once
}

}  // namespace stockline::dem
