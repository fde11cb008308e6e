#include "stockline/dem/material.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "stockline/core/errors.hpp"
#include "stockline/dem/contact_law.hpp"
#include "stockline/dem/simulation.hpp"

namespace stockline::dem {

PairParams PairTable::combine(const Material& a, const Material& b, const Interaction& ab) {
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
  p.damp_c = -2.0 * std::sqrt(5.0 / 6.0) * p.beta;
  p.mu_s = ab.mu_s;
  p.mu_r = ab.mu_r;
  p.eta_r = ab.eta_r;
  p.restitution = ab.restitution;
  return p;
}

PairTable::PairTable(const std::vector<Material>& materials, const std::vector<Interaction>& inter)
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
      table_[a * n_ + b] = combine(materials[a], materials[b], x);
    }
}

const char* to_string(ContactModel m) {
  switch (m) {
    case ContactModel::kHertz: return "hertz";
    case ContactModel::kHertzMindlin: return "hertz_mindlin";
    case ContactModel::kHertzMindlinEpsd: return "hertz_mindlin_epsd";
  }
  return "?";
}

std::vector<std::string> contact_model_names() { return {"hertz", "hertz_mindlin", "hertz_mindlin_epsd"}; }

ContactModel contact_model_from_string(const std::string& name) {
  if (name == "hertz") return ContactModel::kHertz;
  if (name == "hertz_mindlin") return ContactModel::kHertzMindlin;
  if (name == "hertz_mindlin_epsd") return ContactModel::kHertzMindlinEpsd;
  throw core::InputError("unknown contact model '" + name +
                         "'; supported: hertz, hertz_mindlin, hertz_mindlin_epsd");
}

const char* to_string(RunStatus s) {
  switch (s) {
    case RunStatus::kOk: return "ok";
    case RunStatus::kDiverged: return "diverged";
    case RunStatus::kEscaped: return "escaped";
    case RunStatus::kTimeout: return "timeout";
  }
  return "?";
}

}  // namespace stockline::dem
