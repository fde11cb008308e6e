// Placement (docs/dem-engine.md, "API"): particles added one by one, regions filled without overlap and
// the mass-rate sources, all through one random sequential placement, largest particles first.
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <unordered_map>

#include "engine.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/random.hpp"

namespace stockline::dem {

namespace {

// Spatial hash of spheres for overlap-free placement.
class PlacementGrid {
 public:
  explicit PlacementGrid(double h) : h_(h) {}
  void add(const Vec3& x, double r) {
    const auto k = static_cast<int>(pos_.size());
    pos_.push_back(x);
    rad_.push_back(r);
    cells_[key(cell(x.x), cell(x.y), cell(x.z))].push_back(k);
  }
  bool overlaps(const Vec3& x, double r) const {
    const long cx = cell(x.x), cy = cell(x.y), cz = cell(x.z);
    for (long dz = -1; dz <= 1; ++dz)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dx = -1; dx <= 1; ++dx) {
          auto it = cells_.find(key(cx + dx, cy + dy, cz + dz));
          if (it == cells_.end()) continue;
          for (int k : it->second) {
            const double rr = r + rad_[k];
            if (norm2(pos_[k] - x) < rr * rr) return true;
          }
        }
    return false;
  }

 private:
  long cell(double v) const { return static_cast<long>(std::floor(v / h_)); }
  static std::int64_t key(long x, long y, long z) {
    return ((static_cast<std::int64_t>(x) & 0x1FFFFF) << 42) |
           ((static_cast<std::int64_t>(y) & 0x1FFFFF) << 21) | (static_cast<std::int64_t>(z) & 0x1FFFFF);
  }
  double h_;
  std::vector<Vec3> pos_;
  std::vector<double> rad_;
  std::unordered_map<std::int64_t, std::vector<int>> cells_;
};

void region_bounds(const Region& region, Vec3& lo, Vec3& hi) {
  if (const auto* b = std::get_if<BoxRegion>(&region)) {
    lo = b->lo;
    hi = b->hi;
  } else {
    const auto& c = std::get<CylinderRegion>(region);
    lo = c.base - Vec3{c.radius, c.radius, 0.0};
    hi = c.base + Vec3{c.radius, c.radius, c.height};
  }
}

Vec3 sample_in_region(const Region& region, double r, std::mt19937_64& rng) {
  auto lerp = [&](double a, double b) {
    if (b - a <= 2.0 * r) return 0.5 * (a + b);
    return a + r + (b - a - 2.0 * r) * uniform01(rng);
  };
  if (const auto* b = std::get_if<BoxRegion>(&region)) {
    const double x = lerp(b->lo.x, b->hi.x);
    const double y = lerp(b->lo.y, b->hi.y);
    const double z = lerp(b->lo.z, b->hi.z);
    return {x, y, z};
  }
  const auto& c = std::get<CylinderRegion>(region);
  const double rr = std::max(0.0, c.radius - r);
  double u, v;
  do {
    u = 2.0 * uniform01(rng) - 1.0;
    v = 2.0 * uniform01(rng) - 1.0;
  } while (u * u + v * v > 1.0);
  const double z =
      c.height <= 2.0 * r ? c.base.z + 0.5 * c.height : c.base.z + r + (c.height - 2.0 * r) * uniform01(rng);
  return {c.base.x + rr * u, c.base.y + rr * v, z};
}

double draw_radius(const SizeDistribution& d, std::mt19937_64& rng) {
  const auto nf = d.number_fractions();
  const double u = uniform01(rng);
  double acc = 0.0;
  for (std::size_t k = 0; k < nf.size(); ++k) {
    acc += nf[k];
    if (u < acc) return d.radii_m[k];
  }
  return d.radii_m.back();
}

}  // namespace

std::size_t Simulation::Impl::place(const Region& region, const SizeDistribution& sizes, MaterialId mat,
                                    std::size_t count, std::mt19937_64& rng, const Vec3& vel, double jitter,
                                    double mass_limit, double* mass_placed, std::vector<double>* pending,
                                    int attempts, const std::vector<Vec3>* velocity_samples,
                                    std::vector<std::int64_t>* class_counts) {
  Vec3 lo, hi;
  region_bounds(region, lo, hi);
  double rmax = sizes.max_radius();
  for (double r : p.radius) rmax = std::max(rmax, r);
  PlacementGrid grid(2.0 * rmax);
  const Vec3 pad{2 * rmax, 2 * rmax, 2 * rmax};
  const Box near{lo - pad, hi + pad};
  for (std::size_t i = 0; i < p.size(); ++i)
    if (near.contains(p.x[i]) && !(p.flags[i] & ParticleStore::kRemove)) grid.add(p.x[i], p.radius[i]);
  const double rho = materials.at(mat).density_kg_per_m3;
  // Draw the batch first and place the largest particles first: random sequential placement of a wide size
  // distribution jams early when a large sphere comes late among many small ones.
  std::vector<double> batch;
  {
    const double mass_budget = mass_limit > 0.0 ? mass_limit - *mass_placed : 0.0;
    double m_drawn = 0.0;
    if (pending) {
      // Particles drawn earlier that found no room come first: none is ever dropped, so the inserted sizes
      // follow the configured distribution (dropping the failed ones and drawing anew favours the small
      // classes, which fit where the large ones do not).
      for (const double r : *pending) {
        batch.push_back(r);
        m_drawn += rho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
      }
      pending->clear();
    }
    while (batch.size() < count && (mass_limit <= 0.0 || m_drawn < mass_budget)) {
      const double r = draw_radius(sizes, rng);
      batch.push_back(r);
      m_drawn += rho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
    }
    std::stable_sort(batch.begin(), batch.end(), std::greater<double>());
  }
  std::size_t placed = 0;
  double mass = 0.0;
  for (const double r : batch) {
    bool ok = false;
    Vec3 xpos;
    for (int a = 0; a < attempts && !ok; ++a) {
      xpos = sample_in_region(region, r, rng);
      ok = !grid.overlaps(xpos, r);
    }
    if (!ok) {
      // No room now: a source retries the particle at its next attempt; smaller ones go on.
      if (pending) pending->push_back(r);
      continue;
    }
    ParticleInit pi;
    pi.x = xpos;
    pi.radius = r;
    pi.material = mat;
    pi.v = vel;
    if (velocity_samples && !velocity_samples->empty()) {
      const auto k = static_cast<std::size_t>(uniform01(rng) * static_cast<double>(velocity_samples->size()));
      pi.v = (*velocity_samples)[std::min(k, velocity_samples->size() - 1)];
    } else if (jitter > 0.0) {
      pi.v.x += jitter * (2.0 * uniform01(rng) - 1.0);
      pi.v.y += jitter * (2.0 * uniform01(rng) - 1.0);
      pi.v.z += jitter * (2.0 * uniform01(rng) - 1.0);
    }
    p.add(pi, rho);
    grid.add(xpos, r);
    mass += p.mass.back();
    ++placed;
    if (class_counts) {
      class_counts->resize(sizes.radii_m.size(), 0);
      for (std::size_t k = 0; k < sizes.radii_m.size(); ++k)
        if (sizes.radii_m[k] == r) {
          ++(*class_counts)[k];
          break;
        }
    }
  }
  if (mass_placed) *mass_placed += mass;
  if (placed) {
    nl.needs_rebuild = true;
    health.input_since_check = true;
  }
  return placed;
}

void Simulation::Impl::insert_from_sources() {
  for (std::size_t index = 0; index < sources.size(); ++index) {
    auto& src = sources[index];
    SourceState& st = src.state;
    if (st.done || time + 1e-12 < st.next_attempt_s) continue;
    const SourceSpec& sp = src.spec;
    const double due =
        sp.mass_rate_kg_per_s > 0.0
            ? std::min(sp.total_mass_kg, sp.mass_rate_kg_per_s * (time - sp.start_s + sp.interval_s))
            : sp.total_mass_kg;
    if (st.inserted_mass_kg < due || !st.pending_radii.empty()) {
      const std::size_t waiting = st.pending_radii.size();
      const std::size_t got =
          place(sp.region, sp.sizes, sp.material, std::numeric_limits<std::size_t>::max(), st.rng,
                sp.velocity, sp.velocity_jitter_m_per_s, due, &st.inserted_mass_kg, &st.pending_radii,
                sp.attempts_per_particle, &sp.velocity_samples, &st.class_counts);
      st.inserted_count += static_cast<std::int64_t>(got);
      inserted += static_cast<std::int64_t>(got);
      if (st.pending_radii.size() > waiting)
        st.deferred += static_cast<std::int64_t>(st.pending_radii.size() - waiting);
      st.stalled_attempts = (got == 0 && !st.pending_radii.empty()) ? st.stalled_attempts + 1 : 0;
      check_source_keeps_up(index);
    }
    st.next_attempt_s += sp.interval_s;
    if (st.inserted_mass_kg >= sp.total_mass_kg && st.pending_radii.empty()) st.done = true;
  }
}

void Simulation::Impl::check_source_keeps_up(std::size_t index) const {
  // A region too small for the rate: the waiting particles pile up. The source is refused when it has
  // placed nothing for kStalled attempts in a row, or when it is still short of its mass long after the
  // rate says it should have finished (twice the nominal duration plus 0.2 s): it would otherwise
  // insert far fewer, or other, particles than configured.
  const auto& src = sources[index];
  const SourceState& st = src.state;
  const SourceSpec& sp = src.spec;
  if (st.pending_radii.empty()) return;
  constexpr std::int64_t kStalled = 2000;
  const double nominal = sp.mass_rate_kg_per_s > 0.0 ? sp.total_mass_kg / sp.mass_rate_kg_per_s : 0.0;
  const bool late = sp.mass_rate_kg_per_s > 0.0 && time - sp.start_s > 2.0 * nominal + 0.2;
  if (st.stalled_attempts < kStalled && !late) return;
  Vec3 lo, hi;
  region_bounds(sp.region, lo, hi);
  double waiting = 0.0, rmax = 0.0;
  const double rho = materials.at(sp.material).density_kg_per_m3;
  for (const double r : st.pending_radii) {
    waiting += rho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
    rmax = std::max(rmax, r);
  }
  throw core::InputError(
      "insertion source " + std::to_string(index) + ": the region [" + detail::fmt(1e3 * lo.x) + ", " +
      detail::fmt(1e3 * hi.x) + "] x [" + detail::fmt(1e3 * lo.y) + ", " + detail::fmt(1e3 * hi.y) + "] x [" +
      detail::fmt(1e3 * lo.z) + ", " + detail::fmt(1e3 * hi.z) + "] mm has no room for the mass rate " +
      detail::fmt(sp.mass_rate_kg_per_s) + " kg/s: at t = " + detail::fmt(time) + " s, " +
      detail::fmt(st.inserted_mass_kg) + " of " + detail::fmt(sp.total_mass_kg) + " kg are placed and " +
      std::to_string(st.pending_radii.size()) + " drawn particles (" + detail::fmt(waiting) +
      " kg, the largest " + detail::fmt(1e3 * rmax) + " mm in radius) wait for room" +
      (st.stalled_attempts >= kStalled
           ? " after " + std::to_string(st.stalled_attempts) + " attempts in a row"
           : "") +
      ". Inserting anyway would change the size distribution; widen the release region or lower the rate");
}

std::size_t Simulation::add_source(const SourceSpec& s) {
  s.sizes.validate();
  if (s.material >= impl_->materials.size()) throw core::InputError("add_source: unknown material");
  if (!(s.total_mass_kg > 0.0)) throw core::InputError("add_source: total_mass_kg must be > 0");
  if (!(s.interval_s > 0.0)) throw core::InputError("add_source: interval_s must be > 0");
  detail::SourceRuntime r;
  r.spec = s;
  r.state.next_attempt_s = s.start_s;
  const std::size_t k = impl_->sources.size();
  r.state.rng.seed(core::stream_seed(impl_->settings.seed, k));
  impl_->sources.push_back(std::move(r));
  // A mesh accelerator must cover the largest radius a source can insert.
  impl_->cover_radius(s.sizes.max_radius());
  return k;
}

const SourceState& Simulation::source_state(std::size_t index) const {
  return impl_->sources.at(index).state;
}

bool Simulation::sources_done() const {
  for (const auto& s : impl_->sources)
    if (!s.state.done) return false;
  return true;
}

ParticleId Simulation::add_particle(const ParticleInit& pi) {
  if (pi.material >= impl_->materials.size()) throw core::InputError("add_particle: unknown material");
  impl_->cover_radius(pi.radius);
  const ParticleId id = impl_->p.add(pi, impl_->materials[pi.material].density_kg_per_m3);
  impl_->nl.needs_rebuild = true;
  impl_->last.valid = false;
  impl_->health.input_since_check = true;
  return id;
}

std::size_t Simulation::fill_region(const Region& region, const SizeDistribution& sizes, MaterialId material,
                                    std::size_t count, std::uint64_t seed, const Vec3& velocity) {
  sizes.validate();
  if (material >= impl_->materials.size()) throw core::InputError("fill_region: unknown material");
  impl_->cover_radius(sizes.max_radius());
  std::mt19937_64 rng(core::splitmix64(seed));
  double m = 0.0;
  const std::size_t got =
      impl_->place(region, sizes, material, count, rng, velocity, 0.0, 0.0, &m, nullptr, 200);
  impl_->last.valid = false;
  return got;
}

}  // namespace stockline::dem
