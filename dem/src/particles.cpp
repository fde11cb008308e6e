#include "stockline/dem/particles.hpp"

#include <numbers>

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

namespace {
// a[k] = a[order[k]], through `scratch` (which then holds the old buffer, for the next array of this type).
template <class T>
void apply(std::vector<T>& a, const std::vector<std::uint32_t>& order, std::vector<T>& scratch) {
  scratch.resize(order.size());
  const auto n = static_cast<std::int64_t>(order.size());
#pragma omp parallel for schedule(static) if (n > 4096)
  for (std::int64_t k = 0; k < n; ++k)
    scratch[static_cast<std::size_t>(k)] = a[order[static_cast<std::size_t>(k)]];
  a.swap(scratch);
}
}  // namespace

void ParticleStore::permute(const std::vector<std::uint32_t>& o) {
  Scratch& s = scratch_;
  apply(x, o, s.v3);
  apply(v, o, s.v3);
  apply(w, o, s.v3);
  apply(f, o, s.v3);
  apply(t, o, s.v3);
  apply(radius, o, s.d);
  apply(mass, o, s.d);
  apply(inv_mass, o, s.d);
  apply(inv_inertia, o, s.d);
  apply(material, o, s.m);
  apply(flags, o, s.f);
  apply(id, o, s.id);
}

std::size_t ParticleStore::scratch_bytes() const {
  const Scratch& s = scratch_;
  return s.v3.capacity() * sizeof(Vec3) + s.d.capacity() * sizeof(double) +
         s.m.capacity() * sizeof(MaterialId) + s.f.capacity() + s.id.capacity() * sizeof(ParticleId);
}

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
