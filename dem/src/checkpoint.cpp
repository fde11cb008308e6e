// Checkpoint and restart (docs/dem-engine.md, "Checkpoint"): everything that the next steps read is written,
// so that a restarted run continues bitwise identically to an uninterrupted one (same thread count).
#include <sstream>

#include "engine.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/store.hpp"

namespace stockline::dem {

namespace {
std::vector<double> flat(const std::vector<Vec3>& v) {
  std::vector<double> out(v.size() * 3);
  for (std::size_t i = 0; i < v.size(); ++i) {
    out[3 * i] = v[i].x;
    out[3 * i + 1] = v[i].y;
    out[3 * i + 2] = v[i].z;
  }
  return out;
}
std::vector<Vec3> unflat(const std::vector<double>& d) {
  std::vector<Vec3> v(d.size() / 3);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = {d[3 * i], d[3 * i + 1], d[3 * i + 2]};
  return v;
}
template <class T>
std::vector<std::int64_t> ints(const std::vector<T>& v) {
  return std::vector<std::int64_t>(v.begin(), v.end());
}
std::vector<double> pose_data(const Pose& p) {
  std::vector<double> d;
  for (auto& row : p.rot.m)
    for (double x : row) d.push_back(x);
  d.push_back(p.shift.x);
  d.push_back(p.shift.y);
  d.push_back(p.shift.z);
  return d;
}
Pose pose_from(const std::vector<double>& d) {
  Pose p;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) p.rot.m[i][j] = d.at(3 * i + j);
  p.shift = {d.at(9), d.at(10), d.at(11)};
  return p;
}
}  // namespace

void Simulation::write_checkpoint(const std::filesystem::path& file) const {
  const Impl& s = *impl_;
  if (!s.initialised) throw core::InputError("write_checkpoint: the simulation has not started");
  core::H5Writer w(file);
  w.provenance({"dem checkpoint", "<embedded>", "", s.settings.seed});
  w.attr("/", "kind", std::string("checkpoint"));
  w.attr("/", "contact_model", std::string(to_string(s.settings.model)));
  const ParticleStore& p = s.p;
  const std::size_t n = p.size();
  w.write("/particles/x", flat(p.x), "m", "positions", {n, 3});
  w.write("/particles/v", flat(p.v), "m/s", "velocities", {n, 3});
  w.write("/particles/w", flat(p.w), "rad/s", "angular velocities", {n, 3});
  w.write("/particles/f", flat(p.f), "N", "forces of the last evaluation", {n, 3});
  w.write("/particles/t", flat(p.t), "N m", "torques of the last evaluation", {n, 3});
  w.write("/particles/radius", p.radius, "m");
  w.write("/particles/mass", p.mass, "kg");
  w.write("/particles/inv_mass", p.inv_mass, "1/kg");
  w.write("/particles/inv_inertia", p.inv_inertia, "1/(kg m2)");
  w.write("/particles/material", ints(p.material), "1");
  w.write("/particles/flags", ints(p.flags), "1");
  w.write("/particles/id", ints(p.id), "1", "stable ids");
  w.write("/neighbour/x_ref", flat(s.nl.x_ref), "m", "positions at the last neighbour-list build",
          {s.nl.x_ref.size(), 3});
  const std::vector<double> state = {s.time,
                                     s.dt,
                                     s.last.max_overlap,
                                     s.last.elastic_energy,
                                     s.health.last_energy,
                                     s.summary.max_overlap_ratio};
  w.write("/state/doubles", state, "1",
          "time_s, dt_s, max_overlap, elastic_energy_J, last_energy_J, max_overlap_seen");
  const std::vector<std::int64_t> counters = {s.steps,
                                              s.nl.rebuild_count,
                                              s.inserted,
                                              s.removed,
                                              s.last.valid ? 1 : 0,
                                              static_cast<std::int64_t>(p.next_id),
                                              s.nl.needs_rebuild ? 1 : 0,
                                              s.health.have_last_energy ? 1 : 0,
                                              s.health.input_since_check ? 1 : 0,
                                              static_cast<std::int64_t>(s.last.contacts),
                                              static_cast<std::int64_t>(s.last.wall_contacts),
                                              static_cast<std::int64_t>(s.walls.size()),
                                              static_cast<std::int64_t>(s.sources.size())};
  w.write("/state/counters", counters, "1",
          "steps, rebuilds, inserted, removed, forces_valid, next_id, needs_rebuild, have_last_energy, "
          "input, contacts, "
          "wall_contacts, walls, sources");
  std::visit(
      [&](const auto& L) {
        using LD = std::decay_t<decltype(L)>;
        using Law = typename LD::LawType;
        constexpr int S = Law::kStateDoubles;
        if constexpr (S > 0) {
          std::vector<std::int64_t> keys;
          std::vector<double> st;
          if (s.nl.valid) {
            for (std::size_t i = 0; i < n; ++i)
              for (std::uint32_t q = s.nl.row_start[i]; q < s.nl.row_start[i + 1]; ++q) {
                if (!s.nl.pair_active[q]) continue;
                // Canonical form (as the carried history): smaller id first, in its own frame.
                std::uint64_t a = p.id[i], c = p.id[s.nl.nbr[q]];
                auto x = L.pair_state[q];
                if (a > c) {
                  std::swap(a, c);
                  Law::negate(x);
                  if (s.periodic.on && s.nl.pair_image[q])
                    detail::rotate_state<Law>(x, s.periodic, -s.nl.pair_image[q]);
                }
                keys.push_back(static_cast<std::int64_t>(a));
                keys.push_back(static_cast<std::int64_t>(c));
                double b[S];
                Law::pack(x, b);
                st.insert(st.end(), b, b + S);
              }
          } else {
            for (const auto& [k, v] : L.carried) {
              keys.push_back(static_cast<std::int64_t>(k.a));
              keys.push_back(static_cast<std::int64_t>(k.b));
              double b[S];
              Law::pack(v, b);
              st.insert(st.end(), b, b + S);
            }
          }
          // Active set: the contacts between frozen particles, which the list does not hold.
          for (const auto& [k, v] : L.frozen_carried) {
            keys.push_back(static_cast<std::int64_t>(k.a));
            keys.push_back(static_cast<std::int64_t>(k.b));
            double b[S];
            Law::pack(v, b);
            st.insert(st.end(), b, b + S);
          }
          const std::size_t nc = keys.size() / 2;
          w.write("/history/pair_keys", keys, "1", "stable ids (i, j); state of i relative to j", {nc, 2});
          w.write("/history/pair_state", st, "SI", "tangential spring (m), rolling spring torque (N m)",
                  {nc, S});
          std::vector<std::int64_t> wk(L.wall_key.begin(), L.wall_key.end());
          std::vector<double> ws;
          for (const auto& x : L.wall_state) {
            double b[S];
            Law::pack(x, b);
            ws.insert(ws.end(), b, b + S);
          }
          w.write("/history/wall_keys", wk, "1", "per particle slot keys", {n, detail::kWallSlots});
          w.write("/history/wall_state", ws, "SI", "per particle slot states", {n * detail::kWallSlots, S});
        }
      },
      s.law);
  if (s.active.on) {
    std::vector<double> rest = s.active.rest_s;
    rest.resize(n, 0.0);
    w.write("/active_set/rest_s", rest, "s", "per particle: time at rest so far (frozen: flags bit 4)");
    w.write("/active_set/counters", std::vector<std::int64_t>{s.active.freezes, s.active.wakes}, "1",
            "freeze events, wake events");
  }
  for (std::size_t k = 0; k < s.walls.size(); ++k) {
    const auto& wr = s.walls[k];
    const std::string g = "/walls/" + std::to_string(k);
    w.write(g + "/base_pose", pose_data(wr.base), "1", "rotation (row-major) and shift (m)");
    const Motion& m = wr.spec.motion;
    const std::vector<double> md = {static_cast<double>(static_cast<int>(m.kind)),
                                    m.point.x,
                                    m.point.y,
                                    m.point.z,
                                    m.axis.x,
                                    m.axis.y,
                                    m.axis.z,
                                    m.omega_rad_per_s,
                                    m.velocity.x,
                                    m.velocity.y,
                                    m.velocity.z,
                                    m.start_s,
                                    wr.t_set,
                                    wr.enabled ? 1.0 : 0.0};
    w.write(g + "/motion", md, "SI", "kind, point, axis, omega, velocity, start, t_set, enabled");
  }
  for (std::size_t k = 0; k < s.sources.size(); ++k) {
    const auto& st = s.sources[k].state;
    const std::string g = "/sources/" + std::to_string(k);
    w.write(g + "/state",
            std::vector<double>{st.inserted_mass_kg, st.next_attempt_s,
                                st.pending_radii.empty() ? 0.0 : st.pending_radii.front()},
            "SI", "inserted mass (kg), next attempt (s), first pending radius (m)");
    w.write(g + "/counters",
            std::vector<std::int64_t>{st.inserted_count, st.deferred, st.pending_radii.empty() ? 0 : 1,
                                      st.done ? 1 : 0, st.stalled_attempts},
            "1", "inserted, deferred, pending, done, stalled attempts");
    w.write(g + "/pending_radii", st.pending_radii, "m", "drawn radii waiting for room, in retry order");
    w.write(g + "/class_counts", st.class_counts, "1", "particles inserted per size class");
    std::ostringstream rs;
    rs << st.rng;
    w.write_string(g + "/rng", rs.str(), "std::mt19937_64 state");
  }
  w.commit();
}

void Simulation::read_checkpoint(const std::filesystem::path& file) {
  Impl& s = *impl_;
  core::H5Reader r(file);
  if (!r.has_attr("/", "kind") || r.attr_string("/", "kind") != "checkpoint")
    throw core::InputError(file.string() + ": not a stockline DEM checkpoint (root attribute kind)");
  if (r.attr_string("/", "contact_model") != to_string(s.settings.model))
    throw core::InputError(file.string() + ": checkpoint written with contact model " +
                           r.attr_string("/", "contact_model") + ", this scene uses " +
                           to_string(s.settings.model));
  s.init();  // before the store is cleared: a scene built from particles alone takes its step from them
  s.p = ParticleStore{};
  const auto counters = r.integers("/state/counters");
  if (counters.at(11) != static_cast<std::int64_t>(s.walls.size()) ||
      counters.at(12) != static_cast<std::int64_t>(s.sources.size()))
    throw core::InputError(file.string() + ": checkpoint has " + std::to_string(counters[11]) +
                           " walls and " + std::to_string(counters[12]) + " sources; the scene has " +
                           std::to_string(s.walls.size()) + " and " + std::to_string(s.sources.size()));
  ParticleStore& p = s.p;
  p.x = unflat(r.doubles("/particles/x"));
  p.v = unflat(r.doubles("/particles/v"));
  p.w = unflat(r.doubles("/particles/w"));
  p.f = unflat(r.doubles("/particles/f"));
  p.t = unflat(r.doubles("/particles/t"));
  p.radius = r.doubles("/particles/radius");
  p.mass = r.doubles("/particles/mass");
  p.inv_mass = r.doubles("/particles/inv_mass");
  p.inv_inertia = r.doubles("/particles/inv_inertia");
  const auto mat = r.integers("/particles/material");
  const auto flg = r.integers("/particles/flags");
  const auto ids = r.integers("/particles/id");
  p.material.assign(mat.begin(), mat.end());
  p.flags.assign(flg.begin(), flg.end());
  p.id.assign(ids.begin(), ids.end());
  const std::size_t n = p.size();
  // Active set: the frozen flags are in p.flags; the rest timers and counters beside them. Without the active
  // set every particle is active.
  s.active.rest_s.assign(s.active.on ? n : 0, 0.0);
  s.active.freezes = s.active.wakes = 0;
  if (s.active.on && r.exists("/active_set/rest_s")) {
    s.active.rest_s = r.doubles("/active_set/rest_s");
    s.active.rest_s.resize(n, 0.0);
    const auto ac = r.integers("/active_set/counters");
    s.active.freezes = ac.at(0);
    s.active.wakes = ac.at(1);
  }
  if (!s.active.on)
    for (auto& fl : p.flags) fl &= static_cast<std::uint8_t>(~ParticleStore::kFrozen);
  s.nl.x_ref = unflat(r.doubles("/neighbour/x_ref"));
  const auto d = r.doubles("/state/doubles");
  s.time = d.at(0);
  s.dt = d.at(1);
  s.ts.dt_s = s.dt;
  s.last.max_overlap = d.at(2);
  s.last.elastic_energy = d.at(3);
  s.health.last_energy = d.at(4);
  s.summary = RunSummary{};
  s.summary.max_overlap_ratio = d.at(5);
  s.steps = counters.at(0);
  s.nl.rebuild_count = counters.at(1);
  s.inserted = counters.at(2);
  s.removed = counters.at(3);
  s.last.valid = counters.at(4) != 0;
  p.next_id = static_cast<ParticleId>(counters.at(5));
  const bool needs_rebuild = counters.at(6) != 0;
  s.health.have_last_energy = counters.at(7) != 0;
  s.health.input_since_check = counters.at(8) != 0;
  s.last.contacts = static_cast<std::size_t>(counters.at(9));
  s.last.wall_contacts = static_cast<std::size_t>(counters.at(10));
  std::visit(
      [&](auto& L) {
        using LD = std::decay_t<decltype(L)>;
        using Law = typename LD::LawType;
        constexpr int S = Law::kStateDoubles;
        if constexpr (S > 0) {
          const auto keys = r.integers("/history/pair_keys");
          const auto st = r.doubles("/history/pair_state");
          L.carried.clear();
          L.frozen_carried.clear();
          for (std::size_t c = 0; c < keys.size() / 2; ++c) {
            typename LD::State x{};
            Law::unpack(&st[c * S], x);
            auto a = static_cast<std::uint64_t>(keys[2 * c]), b = static_cast<std::uint64_t>(keys[2 * c + 1]);
            if (a > b) {
              std::swap(a, b);
              Law::negate(x);
            }
            L.carried.push_back({{a, b}, x});
          }
          std::sort(L.carried.begin(), L.carried.end(),
                    [](const auto& u, const auto& v) { return u.first < v.first; });
          const auto wk = r.integers("/history/wall_keys");
          const auto ws = r.doubles("/history/wall_state");
          L.wall_key.assign(wk.begin(), wk.end());
          L.wall_state.assign(n * detail::kWallSlots, {});
          for (std::size_t k = 0; k < L.wall_state.size(); ++k) Law::unpack(&ws[k * S], L.wall_state[k]);
        }
      },
      s.law);
  for (std::size_t k = 0; k < s.walls.size(); ++k) {
    auto& wr = s.walls[k];
    const std::string g = "/walls/" + std::to_string(k);
    wr.base = pose_from(r.doubles(g + "/base_pose"));
    const auto md = r.doubles(g + "/motion");
    Motion& m = wr.spec.motion;
    m.kind = static_cast<Motion::Kind>(static_cast<int>(md.at(0)));
    m.point = {md[1], md[2], md[3]};
    m.axis = {md[4], md[5], md[6]};
    m.omega_rad_per_s = md[7];
    m.velocity = {md[8], md[9], md[10]};
    m.start_s = md[11];
    wr.t_set = md[12];
    wr.enabled = md[13] != 0.0;
  }
  for (std::size_t k = 0; k < s.sources.size(); ++k) {
    auto& st = s.sources[k].state;
    const std::string g = "/sources/" + std::to_string(k);
    const auto sd = r.doubles(g + "/state");
    const auto sc = r.integers(g + "/counters");
    if (sd.size() < 3 || sc.size() < 4)
      throw core::InputError(file.string() + ": " + g + ": truncated source state");
    st.inserted_mass_kg = sd[0];
    st.next_attempt_s = sd[1];
    st.inserted_count = sc[0];
    st.deferred = sc[1];
    st.done = sc[3] != 0;
    st.stalled_attempts = sc.size() > 4 ? sc[4] : 0;
    st.pending_radii.clear();
    if (r.exists(g + "/pending_radii"))
      st.pending_radii = r.doubles(g + "/pending_radii");
    else if (sc[2] != 0)
      st.pending_radii.push_back(sd[2]);
    st.class_counts.clear();
    if (r.exists(g + "/class_counts")) st.class_counts = r.integers(g + "/class_counts");
    std::istringstream rs(r.string(g + "/rng"));
    rs >> st.rng;
  }
  s.update_walls(s.time);
  s.nl.valid = false;
  s.rebuild(true);  // the list the original run was using: built from the saved reference positions
  s.nl.needs_rebuild = needs_rebuild;
}

}  // namespace stockline::dem
