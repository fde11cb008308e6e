// The active set (docs/dem-engine.md, "Active set"): particles at rest and away from moving ones are frozen
// (ParticleStore::kFrozen): not integrated, their pairs among themselves neither listed nor evaluated, while
// active particles touch them as static neighbours. Frozen-frozen contact history is set aside here at each
// rebuild and returned when one of the two wakes. Every loop is serial or writes per particle, so the frozen
// set does not depend on the thread count beyond what the forces themselves do.
#include <algorithm>
#include <cmath>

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
    std::vector<typename std::decay_t<decltype(L)>::Carried> keep_frozen, to_list;
    for (const auto& e : L.frozen_carried) {
      const int w = where(e);
      if (w == 1)
        keep_frozen.push_back(e);
      else if (w == 2)
        to_list.push_back(e);
    }
    std::size_t m = 0;
    for (std::size_t k = 0; k < L.carried.size(); ++k) {
      if (where(L.carried[k]) == 1)
        keep_frozen.push_back(L.carried[k]);
      else
        L.carried[m++] = L.carried[k];
    }
    L.carried.resize(m);
    L.carried.insert(L.carried.end(), to_list.begin(), to_list.end());
    L.frozen_carried.swap(keep_frozen);
  });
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
  std::vector<std::uint8_t> moving(n, 0), wake(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (frozen(p, i)) continue;
    const double r = p.radius[i];
    moving[i] = norm2(p.v[i]) >= rest2;
    const bool calm = !moving[i] && norm2(p.w[i]) * r * r < rest2;
    active.rest_s[i] = calm ? active.rest_s[i] + tick : 0.0;
  }
  // Listed pairs: a fast active partner wakes a frozen particle; a moving active partner resets the timer.
  const std::size_t nlist = nl.valid && !nl.row_start.empty() ? nl.row_start.size() - 1 : 0;
  for (std::size_t i = 0; i < std::min(nlist, n); ++i)
    for (std::uint32_t q = nl.row_start[i]; q < nl.row_start[i + 1]; ++q) {
      const std::uint32_t j = nl.nbr[q];
      if (j >= n) continue;
      const bool fi = frozen(p, i), fj = frozen(p, j);
      if (fi != fj) {
        const std::size_t a = fi ? j : i, f = fi ? i : j;
        if (norm2(p.v[a]) > fast2) wake[f] = 1;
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
      if (!frozen(p, i) || wake[i]) continue;
      const Vec3 xb = wr.identity ? p.x[i] : wr.rot_t * (p.x[i] - wr.pose.shift);
      if (detail::wall_hits(wr.spec.shape, wr.accel.get(), xb, p.radius[i], hits) > 0) wake[i] = 1;
    }
  }
  bool changed = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (frozen(p, i)) {
      if (!wake[i]) continue;
      p.flags[i] &= static_cast<std::uint8_t>(~ParticleStore::kFrozen);
      active.rest_s[i] = 0.0;
      --active.frozen;
      ++active.wakes;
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
  for (std::size_t i = 0; i < n; ++i) {
    if (!active.wake_mark[i]) continue;
    active.wake_mark[i] = 0;
    if (!frozen(p, i)) continue;
    p.flags[i] &= static_cast<std::uint8_t>(~ParticleStore::kFrozen);
    if (i < active.rest_s.size()) active.rest_s[i] = 0.0;
    --active.frozen;
    ++active.wakes;
    nl.needs_rebuild = true;
    health.input_since_check = true;
  }
}

}  // namespace stockline::dem
