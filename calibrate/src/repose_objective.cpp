#include "stockline/calibrate/repose_objective.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>

#include "stockline/core/errors.hpp"
#include "stockline/core/format.hpp"

namespace stockline::calibrate {

namespace {
// Round-trip text of a double (17 significant digits): the value the scene parser reads back is the
// value the optimiser asked for, bit for bit.
std::string num(double v) { return core::format_g(v, 17); }

struct Known {
  const char* key;
  const char* alias;
  const char* description;
  double lower, upper, allowed_min, allowed_max;
  bool candidate;
};
// The contact coefficients the repose test is sensitive to, with the bounds the driver scans by default.
constexpr Known kKnown[] = {
    {"material.particle_particle.rolling_damping", "eta_r",
     "coke-coke rolling viscous damping ratio (seed Eq. 8, Table 4: 0.32)", 0.05, 1.0, 0.0, 5.0, true},
    {"material.particle_wall.rolling_damping", "eta_r_wall",
     "coke-wall rolling viscous damping ratio (Table 4: 0.64)", 0.05, 1.0, 0.0, 5.0, true},
    {"material.particle_particle.rolling_friction", "mu_r",
     "coke-coke rolling friction coefficient (Table 4: 0.35)", 0.05, 0.8, 0.0, 2.0, true},
    {"material.particle_particle.sliding_friction", "mu_s",
     "coke-coke sliding friction coefficient (Table 4: 0.57)", 0.2, 1.0, 0.0, 2.0, true},
    {"material.particle_wall.rolling_friction", "mu_r_wall",
     "coke-wall rolling friction coefficient (Table 4: 0.30)", 0.05, 0.8, 0.0, 2.0, false},
    {"material.particle_wall.sliding_friction", "mu_s_wall",
     "coke-wall sliding friction coefficient (Table 4: 0.50)", 0.2, 1.0, 0.0, 2.0, false},
};

// The value of a resolved numeric entry, or NaN when it is not a single number.
double as_number(const std::string& text) {
  double v = std::numeric_limits<double>::quiet_NaN();
  const char* b = text.data();
  const char* e = b + text.size();
  const auto [ptr, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || ptr != e) return std::numeric_limits<double>::quiet_NaN();
  return v;
}
}  // namespace

ReposeObjective::ReposeObjective(core::Config base, std::string prefix, dem::scenes::ReposeConfig scene)
    : base_(std::move(base)), prefix_(std::move(prefix)), scene_(std::move(scene)) {}

ReposeObjective ReposeObjective::parse(core::Section& scene, const std::vector<std::string>& requested) {
  // The scene parser reads every key of the table and calls finish(); what it read, defaults included,
  // is in the config's resolved entries under the table's path.
  dem::scenes::ReposeConfig cfg = dem::scenes::parse_repose_config(scene);
  ReposeObjective o(scene.config().clone(), scene.path(), std::move(cfg));
  const std::string pre = o.prefix_.empty() ? "" : o.prefix_ + ".";
  for (const auto& e : scene.config().resolved())
    if (e.path.compare(0, pre.size(), pre) == 0) {
      core::ResolvedEntry r = e;
      r.path = e.path.substr(pre.size());
      o.resolved_.push_back(std::move(r));
    }
  auto resolved_value = [&](const std::string& key) -> const core::ResolvedEntry* {
    for (const auto& e : o.resolved_)
      if (e.path == key) return &e;
    return nullptr;
  };
  for (const auto& k : kKnown) {
    ParameterSpec p;
    p.name = k.key;
    p.alias = k.alias;
    p.description = k.description;
    // The value the parsed scene holds (with contact_from = "phi0_table" the table's, as the rolling
    // keys are then not read).
    const auto& m = o.scene_.material;
    const std::string key = k.key;
    p.nominal = key == kKnown[0].key   ? m.particle_particle.eta_r
                : key == kKnown[1].key ? m.particle_wall.eta_r
                : key == kKnown[2].key ? m.particle_particle.mu_r
                : key == kKnown[3].key ? m.particle_particle.mu_s
                : key == kKnown[4].key ? m.particle_wall.mu_r
                                       : m.particle_wall.mu_s;
    p.default_lower = k.lower, p.default_upper = k.upper;
    p.allowed_min = k.allowed_min, p.allowed_max = k.allowed_max;
    p.scan_candidate = k.candidate;
    o.specs_.push_back(std::move(p));
  }
  for (const auto& name : requested) {
    const bool known = std::any_of(o.specs_.begin(), o.specs_.end(),
                                   [&](const ParameterSpec& p) { return p.name == name || p.alias == name; });
    if (known) continue;
    const auto* e = resolved_value(name);
    if (!e || !std::isfinite(as_number(e->value))) continue;  // parse_settings names the unknown key
    ParameterSpec p;
    p.name = name;
    p.description = e->description;
    p.nominal = as_number(e->value);
    p.default_lower = p.default_upper = std::numeric_limits<double>::quiet_NaN();
    p.allowed_min = -std::numeric_limits<double>::infinity();
    p.allowed_max = std::numeric_limits<double>::infinity();
    p.scan_candidate = false;
    o.specs_.push_back(std::move(p));
  }
  for (const auto& e : o.resolved_) {
    o.signature_.emplace_back(pre + e.path, e.value);
    if (e.from_default) o.defaults_.push_back(pre + e.path);
  }
  return o;
}

dem::scenes::ReposeConfig ReposeObjective::scene_at(std::span<const double> values) const {
  if (values.size() != specs_.size())
    throw core::InputError("repose objective: " + std::to_string(values.size()) + " values for " +
                           std::to_string(specs_.size()) + " parameters");
  core::Config c = base_.clone();
  const std::string pre = prefix_.empty() ? "" : prefix_ + ".";
  for (std::size_t i = 0; i < specs_.size(); ++i) {
    // A known parameter at the value the scene holds is left alone: a key the scene did not read (the
    // rolling coefficients under contact_from = "phi0_table") must stay unset.
    if (i < std::size(kKnown) && values[i] == specs_[i].nominal) continue;
    c.set(pre + specs_[i].name + "=" + num(values[i]));
  }
  core::Section root = c.root();
  core::Section scene = prefix_.empty() ? root : root.table(prefix_, "the repose-test scene");
  return dem::scenes::parse_repose_config(scene);
}

void ReposeObjective::check(std::span<const double> values) const { (void)scene_at(values); }

ReplicateResult ReposeObjective::run(std::span<const double> v, std::uint64_t seed) const {
  dem::scenes::ReposeConfig cfg = scene_at(v);
  cfg.run.snapshots = 0;  // no ParaView output from calibration replicates
  const dem::scenes::ReposeResult res = dem::scenes::run_repose_test(cfg, seed);
  ReplicateResult r;
  r.ok = res.ok();
  r.angle_deg = res.angle_deg;
  r.time_s = res.wall_time_s;
  if (!r.ok) r.message = std::string(dem::scenes::to_string(res.status)) + ": " + res.status_message;
  return r;
}

}  // namespace stockline::calibrate
