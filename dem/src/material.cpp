#include "stockline/dem/material.hpp"

#include <array>
#include <cmath>
#include <numbers>
#include <sstream>

#include "stockline/core/errors.hpp"
#include "stockline/core/roots.hpp"
#include "stockline/dem/contact_law.hpp"
#include "stockline/dem/simulation.hpp"

namespace stockline::dem {

double realised_restitution(double c, bool limit_force) {
  // RK4 on x'' = -x^1.5 - c sqrt(1.5) x^0.25 x' until x returns to 0 (or the clamped force stays 0 while
  // separating, which ends the contact when attraction is refused).
  const double k = c * std::sqrt(1.5);
  auto acc = [&](double x, double v) {
    if (x <= 0.0) return 0.0;
    const double sx = std::sqrt(x);
    double f = x * sx + k * std::sqrt(sx) * v;
    if (limit_force && f < 0.0) f = 0.0;
    return -f;
  };
  double x = 0.0, v = 1.0;
  const double h = 2e-4;
  for (int step = 0; step < 2000000; ++step) {
    const double k1x = v, k1v = acc(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = acc(x + h * k3x, v + h * k3v);
    const double xn = x + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double vn = v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (xn <= 0.0 && step > 0) {
      // Linear interpolation of the velocity at x = 0.
      const double s = x / (x - xn);
      return -(v + s * (vn - v));
    }
    if (limit_force && vn < 0.0 && acc(xn, vn) == 0.0) return -vn;  // force clamped to zero: free flight
    x = xn;
    v = vn;
  }
  return 0.0;
}

double damping_for_restitution(double e, bool limit_force) {
  if (e >= 1.0) return 0.0;
  const double lo = 0.0;
  double hi = 1.0;
  while (realised_restitution(hi, limit_force) > e) hi *= 2.0;
  return core::bisect([&](double c) { return realised_restitution(c, limit_force) > e; }, lo, hi, 50).mid();
}

PairParams PairTable::combine(const Material& a, const Material& b, const Interaction& ab, DampingMode mode,
                              bool limit_force) {
  if (!(a.shear_modulus_pa > 0) || !(b.shear_modulus_pa > 0))
    throw core::InputError("material '" + a.name + "' or '" + b.name + "': shear modulus must be > 0");
  if (!(ab.restitution > 0.0 && ab.restitution <= 1.0))
    throw core::InputError("interaction " + a.name + "-" + b.name + ": restitution must be in (0, 1]");
  PairParams p;
  const double ya = a.youngs_modulus(), yb = b.youngs_modulus();
  p.y_star = 1.0 / ((1.0 - a.poisson * a.poisson) / ya + (1.0 - b.poisson * b.poisson) / yb);
  p.g_star = 1.0 / ((2.0 - a.poisson) / a.shear_modulus_pa + (2.0 - b.poisson) / b.shear_modulus_pa);
  const double le = std::log(ab.restitution);
  p.beta = le / std::sqrt(le * le + std::numbers::pi * std::numbers::pi);
  p.damp_c = mode == DampingMode::kFormula ? -2.0 * std::sqrt(5.0 / 6.0) * p.beta
                                           : damping_for_restitution(ab.restitution, limit_force);
  p.mu_s = ab.mu_s;
  p.mu_r = ab.mu_r;
  p.eta_r = ab.eta_r;
  p.restitution = ab.restitution;
  return p;
}

PairTable::PairTable(const std::vector<Material>& materials, const std::vector<Interaction>& inter,
                     DampingMode mode, bool limit_force)
    : n_(materials.size()) {
  if (inter.size() != n_ * n_) throw core::InputError("pair table: interaction matrix size mismatch");
  table_.resize(n_ * n_);
  for (std::size_t a = 0; a < n_; ++a)
    for (std::size_t b = 0; b < n_; ++b) {
      const Interaction& x = inter[a * n_ + b];
      const Interaction& y = inter[b * n_ + a];
      if (x.restitution != y.restitution || x.mu_s != y.mu_s || x.mu_r != y.mu_r || x.eta_r != y.eta_r)
        throw core::InputError("pair table: interaction " + materials[a].name + "-" + materials[b].name +
                               " is not symmetric");
      if (b < a) {
        table_[a * n_ + b] = table_[b * n_ + a];
        continue;
      }
      table_[a * n_ + b] = combine(materials[a], materials[b], x, mode, limit_force);
    }
}

namespace {
// The names of STOCKLINE_DEM_CONTACT_LAWS, in the order of ContactModel.
constexpr std::array<const char*, kContactModelCount> kContactModelNames = {
#define STOCKLINE_X(e, name, type) name,
    STOCKLINE_DEM_CONTACT_LAWS(STOCKLINE_X)
#undef STOCKLINE_X
};
}  // namespace

const char* to_string(ContactModel m) {
  const auto k = static_cast<std::size_t>(m);
  return k < kContactModelCount ? kContactModelNames[k] : "?";
}

std::vector<std::string> contact_model_names() {
  return {kContactModelNames.begin(), kContactModelNames.end()};
}

ContactModel contact_model_from_string(const std::string& name) {
  std::string known;
  for (std::size_t k = 0; k < kContactModelCount; ++k) {
    if (name == kContactModelNames[k]) return static_cast<ContactModel>(k);
    known += (k ? ", " : "") + std::string(kContactModelNames[k]);
  }
  throw core::InputError("unknown contact model '" + name + "'; supported: " + known);
}

const char* to_string(RunStatus s) {
  switch (s) {
    case RunStatus::kOk:
      return "ok";
    case RunStatus::kDiverged:
      return "diverged";
    case RunStatus::kEscaped:
      return "escaped";
    case RunStatus::kTimeout:
      return "timeout";
    case RunStatus::kUnmeasurable:
      return "unmeasurable";
  }
  return "?";
}

}  // namespace stockline::dem
