#include "stockline/dem/particles.hpp"

#include <numbers>
#include <stdexcept>

#include "stockline/core/errors.hpp"

namespace stockline::dem {

void ParticleStore::reserve(std::size_t n) {
  x.reserve(n);
  v.reserve(n);
  w.reserve(n);
  f.reserve(n);
  t.reserve(n);
  radius.reserve(n);
  mass.reserve(n);
  inv_mass.reserve(n);
  inv_inertia.reserve(n);
  material.reserve(n);
  flags.reserve(n);
  id.reserve(n);
}

ParticleId ParticleStore::add(const ParticleInit& p, double density) {
  if (!(p.radius > 0.0)) throw core::InputError("particle radius must be > 0");
  const double m = density * 4.0 / 3.0 * std::numbers::pi * p.radius * p.radius * p.radius;
  const double inertia = 0.4 * m * p.radius * p.radius;
  x.push_back(p.x);
  v.push_back(p.fixed ? Vec3{} : p.v);
  w.push_back(p.fixed ? Vec3{} : p.w);
  f.push_back({});
  t.push_back({});
  radius.push_back(p.radius);
  mass.push_back(m);
  inv_mass.push_back(p.fixed ? 0.0 : 1.0 / m);
  inv_inertia.push_back(p.fixed ? 0.0 : 1.0 / inertia);
  material.push_back(p.material);
  flags.push_back(p.fixed ? kFixed : 0);
  id.push_back(next_id);
  return next_id++;
}

void ParticleStore::permute(const std::vector<std::uint32_t>& o) {
  const std::size_t n = size();
  cycles_.clear();
  kept_ = o.size() != n;
  if (kept_) {
    for (std::size_t k = 0; k < o.size(); ++k)
      if (o[k] < k || o[k] >= n || (k > 0 && o[k] <= o[k - 1])) {
        cycles_.clear();
        kept_ = false;
        throw std::logic_error(
            "ParticleStore::permute: a shorter order must list kept indices in increasing order");
      }
    cycles_.assign(o.begin(), o.end());
  } else {
    if (n >= kCycleStart) throw std::logic_error("ParticleStore::permute: too many particles");
    std::vector<bool> seen(n, false);
    for (std::size_t s = 0; s < n; ++s) {
      if (seen[s] || o[s] == s) continue;
      std::size_t k = s;
      cycles_.push_back(static_cast<std::uint32_t>(s) | kCycleStart);
      seen[s] = true;
      while (o[k] != s) {
        k = o[k];
        if (k >= n || seen[k]) {
          cycles_.clear();
          throw std::logic_error("ParticleStore::permute: order is not a permutation");
        }
        seen[k] = true;
        cycles_.push_back(static_cast<std::uint32_t>(k));
      }
    }
  }
  // The arrays are independent: two threads share them when the re-sort moves many particles.
  const bool par = cycles_.size() > 4096;
#pragma omp parallel sections if (par)
  {
#pragma omp section
    {
      permute_like(x);
      permute_like(v);
      permute_like(w);
      permute_like(material);
      permute_like(flags);
      permute_like(id);
    }
#pragma omp section
    {
      permute_like(f);
      permute_like(t);
      permute_like(radius);
      permute_like(mass);
      permute_like(inv_mass);
      permute_like(inv_inertia);
    }
  }
}

std::size_t ParticleStore::scratch_bytes() const { return cycles_.capacity() * sizeof(std::uint32_t); }

std::size_t ParticleStore::compact() {
  std::vector<std::uint32_t> keep;
  keep.reserve(size());
  for (std::size_t i = 0; i < size(); ++i)
    if (!(flags[i] & kRemove)) keep.push_back(static_cast<std::uint32_t>(i));
  const std::size_t removed = size() - keep.size();
  if (removed) permute(keep);
  return removed;
}

std::int64_t ParticleStore::index_of(ParticleId pid) const {
  for (std::size_t i = 0; i < id.size(); ++i)
    if (id[i] == pid) return static_cast<std::int64_t>(i);
  return -1;
}

double ParticleStore::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < size(); ++i) {
    e += 0.5 * mass[i] * norm2(v[i]);
    const double inertia = 0.4 * mass[i] * radius[i] * radius[i];
    e += 0.5 * inertia * norm2(w[i]);
  }
  return e;
}

double ParticleStore::total_mass() const {
  double m = 0.0;
  for (double x_ : mass) m += x_;
  return m;
}

}  // namespace stockline::dem
