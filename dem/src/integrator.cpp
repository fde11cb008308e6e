// The time step (docs/physics.md, "Integration and time step"): velocity Verlet with the second half kick
// in the force kernel, the kill plane and the escape domain, the health checks and the stable step.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "engine.hpp"
#include "stockline/core/errors.hpp"
#include "wall_geometry.hpp"

namespace stockline::dem {

using detail::fmt;
using detail::kParallelMin;

void Simulation::Impl::fail(RunStatus s, const std::string& msg) {
  if (summary.status != RunStatus::kOk) return;
  summary.status = s;
  summary.message = msg + " (t = " + fmt(time) + " s, step " + std::to_string(steps) + ")";
}

double Simulation::Impl::potential_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) e -= p.mass[i] * dot(settings.gravity, p.x[i]);
  return e;
}

// Cold path of the overlap check: the contact with the largest overlap ratio, found again by the force pass's
// own geometry (the listed pairs with their periodic images, and every enabled wall) at the positions of the
// last force evaluation, described by ids, radii, positions, speeds and whether the active set holds them,
// so that a diverged run says where and between what it failed.
std::string Simulation::Impl::describe_max_overlap() const {
  const std::size_t n = p.size();
  auto mm = [](double v) { return fmt(v * 1e3); };
  auto who = [&](std::size_t i) {
    const Vec3& x = p.x[i];
    std::string s = "particle id " + std::to_string(p.id[i]) + " (r = " + mm(p.radius[i]) + " mm at (" +
                    mm(x.x) + ", " + mm(x.y) + ", " + mm(x.z) + ") mm, " + fmt(norm(p.v[i])) + " m/s";
    if (active.on) {
      const bool fr = (p.flags[i] & ParticleStore::kFrozen) != 0;
      s += fr ? ", frozen" : ", active";
      if (fr && settings.active_set.wake_depth_m > 0.0 && active.columns.valid)
        s += deep(i) ? ", deep" : ", not deep";
    }
    return s + ")";
  };
  double best = 0.0;
  std::string what;
  for_each_listed_pair([&](std::size_t i, std::size_t j, const Vec3& xj, int k) {
    const double ov = p.radius[i] + p.radius[j] - norm(p.x[i] - xj);
    const double ratio = ov / std::min(p.radius[i], p.radius[j]);
    if (ratio > best) {
      best = ratio;
      what = who(i) + " and " + who(j) + (k ? " (its periodic image " + std::to_string(k) + ")" : "") +
             ", overlap " + mm(ov) + " mm";
    }
  });
  detail::WallHit hits[detail::kMaxHitsPerWall];
  for (const detail::WallRuntime& wr : walls) {
    if (!wr.enabled) continue;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 xb = wr.identity ? p.x[i] : wr.rot_t * (p.x[i] - wr.pose.shift);
      const int nh = detail::wall_hits(wr.spec.shape, wr.accel.get(), xb, p.radius[i], hits);
      for (int h = 0; h < nh; ++h)
        if (hits[h].overlap / p.radius[i] > best) {
          best = hits[h].overlap / p.radius[i];
          what = who(i) + " and wall '" + wr.spec.name + "', overlap " + mm(hits[h].overlap) + " mm";
        }
    }
  }
  return what.empty() ? std::string() : "largest: " + fmt(best) + " between " + what;
}

bool Simulation::Impl::health_check() {
  const HealthSettings& hs = settings.health;
  const std::size_t n = p.size();
  double vmax2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 &x = p.x[i], &v = p.v[i];
    if (!std::isfinite(x.x + x.y + x.z + v.x + v.y + v.z)) {
      fail(RunStatus::kDiverged, "non-finite position or velocity of particle id " + std::to_string(p.id[i]));
      return false;
    }
    vmax2 = std::max(vmax2, norm2(v));
  }
  if (std::sqrt(vmax2) > hs.max_speed_m_per_s) {
    fail(RunStatus::kDiverged, "particle speed " + fmt(std::sqrt(vmax2)) + " m/s above the limit " +
                                   fmt(hs.max_speed_m_per_s) + " m/s");
    return false;
  }
  summary.max_overlap_ratio = std::max(summary.max_overlap_ratio, last.max_overlap);
  if (last.max_overlap > hs.max_overlap_ratio) {
    fail(RunStatus::kDiverged, "overlap " + fmt(last.max_overlap) + " of the radius above the limit " +
                                   fmt(hs.max_overlap_ratio) + " (time step too large or impact too fast; " +
                                   describe_max_overlap() + ")");
    return false;
  }
  if (hs.check_energy) {
    const double ke = p.kinetic_energy();
    const double e = ke + potential_energy() + last.elastic_energy;
    if (health.have_last_energy && !health.input_since_check) {
      const double allowed =
          hs.energy_growth_rel * (ke + last.elastic_energy) + hs.energy_floor_j_per_kg * p.total_mass();
      if (e - health.last_energy > allowed) {
        fail(RunStatus::kDiverged, "energy grew by " + fmt(e - health.last_energy) +
                                       " J without input (allowed " + fmt(allowed) + " J)");
        return false;
      }
    }
    health.last_energy = e;
    health.have_last_energy = true;
  }
  health.input_since_check = false;
  return true;
}

double Simulation::Impl::drift() {
  const auto n = static_cast<std::int64_t>(p.size());
  const double h = 0.5 * dt;
  double disp2 = 0.0;
  Vec3* __restrict x = p.x.data();
  Vec3* __restrict v = p.v.data();
  Vec3* __restrict w = p.w.data();
  const Vec3* __restrict f = p.f.data();
  const Vec3* __restrict t = p.t.data();
  const double* __restrict im = p.inv_mass.data();
  const double* __restrict ii = p.inv_inertia.data();
  const Vec3* __restrict xr = nl.x_ref.size() == p.size() ? nl.x_ref.data() : nullptr;
  const double step = dt;
  // Without the active set each thread takes its range of the force pass's partition (the particles it
  // evaluated and kicked: their data stays in its core's cache; 6-8 % off the 2-thread pour); with it, and
  // without a partition for these particles, static chunks (the partition gives the frozen tail, nothing to
  // drift, to the last thread). Every particle is done on its own, so the split does not change a bit.
  const std::vector<std::int64_t>& R = part.ranges;
  const int T = static_cast<int>(R.size()) - 1;
  const bool by_range = !active.on && T > 1 && R.back() == n;
  const std::uint8_t* __restrict fl = active.on ? p.flags.data() : nullptr;
  const auto m = static_cast<std::int64_t>(active.on ? moving_end() : p.size());
  auto one = [&](std::int64_t i, double& d2) {
    v[i] += f[i] * (h * im[i]);
    w[i] += t[i] * (h * ii[i]);
    x[i] += v[i] * step;
    if (xr) d2 = std::max(d2, norm2(x[i] - xr[i]));
  };
  if (by_range) {
#pragma omp parallel num_threads(T) reduction(max : disp2) if (m > kParallelMin)
    {
      const int nt = omp_get_num_threads(), tid = omp_get_thread_num();
      std::int64_t lo = 0, hi = 0;
      if (nt == T)
        lo = R[static_cast<std::size_t>(tid)], hi = R[static_cast<std::size_t>(tid) + 1];
      else if (tid == 0)
        hi = m;
      for (std::int64_t i = lo; i < hi; ++i) one(i, disp2);
    }
    return disp2;
  }
  if (fl) {
    // Frozen particles are not integrated.
#pragma omp parallel for schedule(static) reduction(max : disp2) if (m > kParallelMin)
    for (std::int64_t i = 0; i < m; ++i) {
      if (fl[i] & ParticleStore::kFrozen) continue;
      one(i, disp2);
    }
    return disp2;
  }
#pragma omp parallel for schedule(static) reduction(max : disp2) if (m > kParallelMin)
  for (std::int64_t i = 0; i < m; ++i) one(i, disp2);
  return disp2;
}

// Kill plane and escape domain: particles below the plane (or outside the domain with remove_escaped) are
// flagged for removal at the rebuild; false when one escaped the domain otherwise (the run fails).
bool Simulation::Impl::remove_lost() {
  if (!settings.kill_below_z && !settings.domain) return true;
  for (std::size_t i = 0, m = moving_end(); i < m; ++i) {  // a frozen particle has not moved
    if (p.flags[i] & ParticleStore::kRemove) continue;
    if (settings.kill_below_z && p.x[i].z < *settings.kill_below_z) {
      p.flags[i] |= ParticleStore::kRemove;
      nl.needs_rebuild = true;
    } else if (settings.domain && !settings.domain->contains(p.x[i])) {
      if (settings.remove_escaped) {
        p.flags[i] |= ParticleStore::kRemove;
        nl.needs_rebuild = true;
      } else {
        fail(RunStatus::kEscaped, "particle id " + std::to_string(p.id[i]) + " left the domain at (" +
                                      fmt(p.x[i].x) + ", " + fmt(p.x[i].y) + ", " + fmt(p.x[i].z) + ") m");
        return false;
      }
    }
  }
  return true;
}

bool Simulation::Impl::do_step() {
  if (summary.status != RunStatus::kOk) return false;
  if (!initialised) init();
  if (!last.valid) {
    if (nl.needs_rebuild || !nl.valid) rebuild(false);
    if (summary.status != RunStatus::kOk) return false;
    update_walls(time);
    evaluate_forces(0.0, false);
    last.valid = true;
  }
  const double disp2 = drift();
  time += dt;
  ++steps;
  if (periodic.on) wrap_periodic();
  if (!sources.empty()) insert_from_sources();
  if (!remove_lost()) return false;
  if (active.on) update_active_set();
  if (nl.needs_rebuild || !nl.valid || disp2 > 0.25 * skin * skin) rebuild(false);
  if (summary.status != RunStatus::kOk) return false;  // the rebuild found the run broken
  update_walls(time);
  evaluate_forces(dt, true);
  if (settings.health.every_steps > 0 && steps % settings.health.every_steps == 0) return health_check();
  return true;
}

TimeStepInfo compute_time_step(const std::vector<Material>& materials, const std::vector<MaterialId>& pm,
                               double r, double v_max, double dt_fraction, double dt_req, bool force) {
  TimeStepInfo ts;
  ts.rayleigh_s = std::numeric_limits<double>::infinity();
  ts.hertz_s = std::numeric_limits<double>::infinity();
  const double vol = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  for (MaterialId a : pm) {
    const Material& ma = materials.at(a);
    ts.rayleigh_s =
        std::min(ts.rayleigh_s, std::numbers::pi * r * std::sqrt(ma.density_kg_per_m3 / ma.shear_modulus_pa) /
                                    (0.1631 * ma.poisson + 0.8766));
    for (std::size_t b = 0; b < materials.size(); ++b) {
      const bool particle_b = std::find(pm.begin(), pm.end(), b) != pm.end();
      const double y = PairTable::combine(ma, materials[b], Interaction{}, DampingMode::kFormula).y_star;
      const double m_a = ma.density_kg_per_m3 * vol;
      double m_eff, r_eff;
      if (particle_b) {
        const double m_b = materials[b].density_kg_per_m3 * vol;
        m_eff = m_a * m_b / (m_a + m_b);
        r_eff = 0.5 * r;
      } else {
        m_eff = m_a;
        r_eff = r;
      }
      ts.hertz_s = std::min(ts.hertz_s, 2.87 * std::pow(m_eff * m_eff / (r_eff * y * y * v_max), 0.2));
    }
  }
  ts.reference_s = std::min(ts.rayleigh_s, ts.hertz_s);
  ts.bound_s = std::min(kRayleighBound * ts.rayleigh_s, kHertzBound * ts.hertz_s);
  const double dt = dt_req > 0.0 ? dt_req : dt_fraction * ts.reference_s;
  if (dt > ts.bound_s && !force) {
    std::ostringstream m;
    m.precision(4);
    m << (dt_req > 0.0 ? "requested time step " : "time step dt_fraction * min(T_R, t_c) = ") << dt
      << " s is above the stable bound " << ts.bound_s << " s = min(" << kRayleighBound << " T_R, "
      << kHertzBound << " t_c) with Rayleigh time T_R = " << ts.rayleigh_s << " s (r = " << r
      << " m) and Hertz time t_c = " << ts.hertz_s << " s (v = " << v_max
      << " m/s); use a smaller step or force it (force_dt)";
    throw core::InputError(m.str());
  }
  ts.dt_s = dt;
  ts.forced = dt > ts.bound_s;
  return ts;
}

}  // namespace stockline::dem
