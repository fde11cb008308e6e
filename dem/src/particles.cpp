#include "stockline/dem/particles.hpp"

#include <numbers>

#include "stockline/core/errors.hpp"

namespace stockline::dem {

void ParticleStore::reserve(std::size_t n) {
  x.reserve(n); v.reserve(n); w.reserve(n); f.reserve(n); t.reserve(n);
  radius.reserve(n); mass.reserve(n); inv_mass.reserve(n); inv_inertia.reserve(n);
  material.reserve(n); flags.reserve(n); id.reserve(n);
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
template <class T>
void apply(std::vector<T>& a, const std::vector<std::uint32_t>& order) {
  std::vector<T> b(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) b[k] = a[order[k]];
  a.swap(b);
}
}  // namespace

void ParticleStore::permute(const std::vector<std::uint32_t>& o) {
  apply(x, o); apply(v, o); apply(w, o); apply(f, o); apply(t, o);
  apply(radius, o); apply(mass, o); apply(inv_mass, o); apply(inv_inertia, o);
  apply(material, o); apply(flags, o); apply(id, o);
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
