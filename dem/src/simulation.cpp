// The facade of the engine (docs/dem-engine.md): set-up, the run loop and the accessors. The engine's rooms
// are listed in engine.hpp.
#include "stockline/dem/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <sstream>

#include "engine.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/format.hpp"
#include "stockline/core/random.hpp"
#include "stockline/core/units.hpp"

namespace stockline::dem {

using detail::fmt;
using detail::kWallSlots;
using detail::LawData;

namespace detail {

std::string fmt(double v) { return core::format_g(v, 4); }

}  // namespace detail

void Simulation::Impl::ensure_interactions() {
  const std::size_t n = materials.size();
  if (interactions.size() == n * n) return;
  std::vector<Interaction> next(n * n);
  const std::size_t old = n - 1;
  for (std::size_t a = 0; a < old; ++a)
    for (std::size_t b = 0; b < old; ++b) next[a * n + b] = interactions[a * old + b];
  interactions.swap(next);
}

void Simulation::Impl::init() {
  if (initialised) return;
  if (materials.empty()) throw core::InputError("simulation: no material defined");
  table = PairTable(materials, interactions, settings.law.damping, settings.law.limit_force);
  // Particle materials and radii present or to come.
  std::vector<MaterialId> pm;
  double r_min = settings.r_min_m;
  auto note = [&](MaterialId m, double r) {
    if (std::find(pm.begin(), pm.end(), m) == pm.end()) pm.push_back(m);
    if (settings.r_min_m <= 0.0) r_min = r_min > 0.0 ? std::min(r_min, r) : r;
  };
  for (std::size_t i = 0; i < p.size(); ++i) note(p.material[i], p.radius[i]);
  for (const auto& s : sources) note(s.spec.material, s.spec.sizes.min_radius());
  if (pm.empty()) pm.push_back(0);
  if (!(r_min > 0.0))
    throw core::InputError("simulation: no particles or sources to choose the time step from; set r_min_m");
  ts = compute_time_step(materials, pm, r_min, settings.v_max_m_per_s, settings.dt_fraction, settings.dt_s,
                         settings.force_dt);
  dt = ts.dt_s;
  skin = settings.skin_m > 0.0 ? settings.skin_m : 0.5 * r_min;
  if (settings.periodic_sector_rad) {
    const double a = *settings.periodic_sector_rad;
    if (!(a > 0.0 && a <= std::numbers::pi + 1e-12))
      throw core::InputError("simulation: periodic sector angle " + fmt(core::rad_to_deg(a)) +
                             " deg is outside (0, 180] deg");
    periodic.set(a);
  }
  if (settings.active_set.enabled) {
    const ActiveSetSettings& a = settings.active_set;
    if (!(a.every_steps >= 1 && a.rest_speed_m_per_s >= 0.0 && a.rest_time_s >= 0.0 &&
          a.wake_speed_m_per_s >= a.rest_speed_m_per_s && a.wake_force_ratio > 0.0 && a.wake_depth_m >= 0.0 &&
          a.wake_overlap_ratio > 0.0))
      throw core::InputError(
          "simulation: active set needs every_steps >= 1, rest speed and time >= 0, a wake "
          "speed at least the rest speed, a wake force ratio > 0, a wake depth >= 0 and a wake overlap "
          "ratio > 0");
    active.on = true;
  }
  detail::emplace_law(law, settings.model);
  detail::with_history(law, [&](auto& L) {
    L.wall_key.assign(p.size() * kWallSlots, 0);
    L.wall_state.assign(p.size() * kWallSlots, {});
  });
  for (std::size_t k = 0; k < sources.size(); ++k) {
    auto& s = sources[k];
    s.state.rng.seed(core::stream_seed(settings.seed, k));
    s.state.next_attempt_s = s.spec.start_s;
  }
  initialised = true;
  nl.needs_rebuild = true;
}

// ============================================================================================ facade
Simulation::Simulation(SimulationSettings settings) : impl_(std::make_unique<Impl>()) {
  impl_->settings = std::move(settings);
  impl_->law.emplace<LawData<HertzLaw>>();
}
Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

MaterialId Simulation::add_material(const Material& m) {
  if (impl_->initialised) throw core::InputError("add_material: the simulation is already initialised");
  if (impl_->materials.size() >= 65535) throw core::InputError("too many materials");
  impl_->materials.push_back(m);
  impl_->ensure_interactions();
  return static_cast<MaterialId>(impl_->materials.size() - 1);
}

void Simulation::set_interaction(MaterialId a, MaterialId b, const Interaction& i) {
  if (impl_->initialised) throw core::InputError("set_interaction: the simulation is already initialised");
  const std::size_t n = impl_->materials.size();
  if (a >= n || b >= n) throw core::InputError("set_interaction: unknown material");
  impl_->interactions[a * n + b] = i;
  impl_->interactions[b * n + a] = i;
}

std::size_t Simulation::remove_if(const std::function<bool(const ParticleStore&, std::size_t)>& pred) {
  std::size_t k = 0;
  for (std::size_t i = 0; i < impl_->p.size(); ++i)
    if (!(impl_->p.flags[i] & ParticleStore::kRemove) && pred(impl_->p, i)) {
      impl_->p.flags[i] |= ParticleStore::kRemove;
      ++k;
    }
  if (k) {
    if (impl_->initialised) {
      impl_->rebuild(false);
    } else {
      impl_->p.compact();
      impl_->removed += static_cast<std::int64_t>(k);
    }
    impl_->last.valid = false;
  }
  return k;
}

void Simulation::initialise() { impl_->init(); }

bool Simulation::step() {
  const bool ok = impl_->do_step();
  return ok;
}

RunSummary Simulation::run(double until, double interval, const std::function<bool(const Simulation&)>& cb,
                           double max_wall_s) {
  impl_->init();
  const auto t0 = std::chrono::steady_clock::now();
  double psteps = 0.0;
  double next_cb = interval > 0.0 ? impl_->time + interval : std::numeric_limits<double>::infinity();
  bool stopped = false;
  double last_cb_time = -1.0;
  while (impl_->time < until - 0.5 * impl_->dt) {
    const double n = static_cast<double>(impl_->p.size());
    if (!impl_->do_step()) break;
    psteps += n;
    if (impl_->time >= next_cb - 0.5 * impl_->dt) {
      next_cb += interval;
      last_cb_time = impl_->time;
      if (cb && !cb(*this)) {
        stopped = true;
        break;
      }
    }
    if (max_wall_s > 0.0 && impl_->steps % 64 == 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > max_wall_s) {
      impl_->fail(RunStatus::kTimeout, "wall-clock limit " + fmt(max_wall_s) + " s reached");
      break;
    }
  }
  if (!stopped && cb && interval > 0.0 && last_cb_time != impl_->time && impl_->summary.ok()) cb(*this);
  RunSummary& s = impl_->summary;
  s.stopped_by_callback = stopped;
  s.steps = impl_->steps;
  s.time_s = impl_->time;
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.particles = static_cast<std::int64_t>(impl_->p.size());
  s.inserted = impl_->inserted;
  s.removed = impl_->removed;
  s.rebuilds = impl_->nl.rebuild_count;
  s.max_overlap_ratio = std::max(s.max_overlap_ratio, impl_->last.max_overlap);
  s.kinetic_energy_j = impl_->p.kinetic_energy();
  s.particle_steps_per_s = s.wall_s > 0.0 ? psteps / s.wall_s : 0.0;
  return s;
}

const RunSummary& Simulation::summary() const { return impl_->summary; }
const ParticleStore& Simulation::particles() const { return impl_->p; }
ParticleStore& Simulation::particles_mutable() {
  impl_->health.input_since_check = true;
  impl_->active.end_of_size = static_cast<std::size_t>(-1);  // flags may change: loop over all
  impl_->part.uniform_size = static_cast<std::size_t>(-1);   // and materials: scan them again
  return impl_->p;
}
double Simulation::time() const { return impl_->time; }
std::int64_t Simulation::step_count() const { return impl_->steps; }
double Simulation::dt() const { return impl_->dt; }
const TimeStepInfo& Simulation::time_step() const { return impl_->ts; }
const SimulationSettings& Simulation::settings() const { return impl_->settings; }
const std::vector<Material>& Simulation::materials() const { return impl_->materials; }
double Simulation::kinetic_energy() const { return impl_->p.kinetic_energy(); }
double Simulation::potential_energy() const { return impl_->potential_energy(); }
std::size_t Simulation::contact_count() const { return impl_->last.contacts; }
std::size_t Simulation::wall_contact_count() const { return impl_->last.wall_contacts; }
double Simulation::max_overlap_ratio() const { return impl_->last.max_overlap; }
std::size_t Simulation::frozen_count() const { return impl_->active.frozen; }
std::int64_t Simulation::freeze_events() const { return impl_->active.freezes; }
std::int64_t Simulation::wake_events() const { return impl_->active.wakes; }

std::size_t Simulation::memory_bytes() const {
  const Impl& s = *impl_;
  auto b = [](const auto& v) {
    return v.capacity() * sizeof(typename std::decay_t<decltype(v)>::value_type);
  };
  std::size_t m = b(s.p.x) + b(s.p.v) + b(s.p.w) + b(s.p.f) + b(s.p.t) + b(s.p.radius) + b(s.p.mass) +
                  b(s.p.inv_mass) + b(s.p.inv_inertia) + b(s.p.material) + b(s.p.flags) + b(s.p.id) +
                  b(s.nl.x_ref);
  const detail::NeighbourList& nl = s.nl;
  m += b(nl.row_start) + b(nl.nbr) + b(nl.col_start) + b(nl.col_pair) + b(nl.pair_active) + b(s.part.pair_f) +
       b(s.part.pair_tj) + b(s.part.xrow_start) + b(s.part.xcol_start) + b(s.part.xcol_slot) +
       b(s.part.tail_touched) + b(nl.grid.cell_of) + b(nl.grid.cell_start) + b(nl.grid.cell_items);
  // Scratch kept between rebuilds counts too.
  m += s.p.scratch_bytes() + b(nl.index_of_id) + b(nl.soa);
  m += b(s.active.rest_s) + b(s.active.wake_mark);
  for (const auto& f : nl.found) m += b(f);
  std::visit(
      [&](const auto& L) {
        m += b(L.pair_state) + b(L.wall_key) + b(L.wall_state) + b(L.carried) + b(L.frozen_carried);
      },
      s.law);
  return m;
}

}  // namespace stockline::dem
