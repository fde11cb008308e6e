#include "stockline/design/results_io.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "stockline/core/format.hpp"

namespace stockline::design {

namespace {

// A TOML float with 10 significant digits.
std::string num(double v, int digits = 10) { return core::format_toml_float(v, digits); }

std::string toml_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string circle_name(std::size_t k) {
  char b[24];
  std::snprintf(b, sizeof b, "%03zu", k + 1);
  return b;
}

}  // namespace

std::string program_toml(const Program& p) {
  std::ostringstream o;
  o << "[charging]\n";
  for (const auto& r : p) {
    o << "[[charging.rings]]\n";
    o << "chute_angle_deg = " << num(r.chute_angle_deg) << "\n";
    o << "circles = " << static_cast<long>(std::llround(r.circles)) << "\n";
    o << "mass_per_circle_kg = " << num(r.mass_per_circle_kg) << "\n";
  }
  return o.str();
}

std::string growth_config_text(const core::Config& dc, const DesignConfig& cfg, const Program& p) {
  std::vector<std::string> order;
  std::map<std::string, std::vector<const core::ResolvedEntry*>> groups;
  for (const auto& e : dc.resolved()) {
    bool growth_key = false;
    for (const auto& s : growth_sections()) growth_key = growth_key || e.path.rfind(s + ".", 0) == 0;
    if (!growth_key) continue;
    const auto dot = e.path.rfind('.');
    const std::string g = e.path.substr(0, dot);
    if (!groups.count(g)) order.push_back(g);
    groups[g].push_back(&e);
  }
  std::ostringstream o;
  o << "# A growth config written by `stockline design` for the program it found (" << describe(p) << ").\n"
    << "# The furnace, material, chute, trajectory, angle-law, grid and solver sections are the design "
       "config's\n"
    << "# (" << dc.source_name() << "), resolved with their defaults and absolute file paths.\n"
    << "kind = \"growth\"\nname = " << toml_string(cfg.name + "-designed") << "\nmodels = ["
    << toml_string(cfg.model) << "]\n";
  for (const auto& g : order) {
    const auto br = g.rfind('[');
    if (g.back() == ']' && br != std::string::npos)
      o << "\n[[" << g.substr(0, br) << "]]\n";
    else
      o << "\n[" << g << "]\n";
    for (const auto* e : groups[g]) {
      const std::string leaf = e->path.substr(e->path.rfind('.') + 1);
      std::string value = e->value;
      if (e->path == "angles.law_file")
        value = toml_string(std::filesystem::absolute(cfg.growth.law_origin).lexically_normal().string());
      if (e->path == "trajectory.dem_file" && !cfg.growth.dem_file.empty())
        value = toml_string(std::filesystem::absolute(cfg.growth.dem_file).lexically_normal().string());
      o << leaf << " = " << value << "\n";
    }
  }
  o << "\n" << program_toml(p);
  return o.str();
}

void write_design(core::H5Writer& w, const DesignConfig& cfg, const DesignResult& r,
                  const std::string& program, const std::string& growth_config) {
  const bool vol = cfg.objective.measure == Measure::kVolume;
  const auto& g = cfg.growth.setup;
  w.attr("/", "name", cfg.name);
  w.attr("/", "model", cfg.model);
  w.attr("/", "seed", static_cast<std::int64_t>(cfg.optimizer.seed));
  w.attr("/", "status", r.status);
  w.attr("/", "message", r.message);
  w.attr("/", "throat_radius_m", g.throat_radius_m);
  w.attr("/", "bulk_density_kg_per_m3", g.bulk_density);
  w.attr("/", "measure", std::string(vol ? "volume" : "thickness"));
  w.attr("/", "measure_units", std::string(vol ? "1" : "m"));
  w.attr("/", "profile", std::string(cfg.target.profile == Profile::kThickness ? "thickness" : "stock-line"));

  // target on the design's grid
  w.attr("/target", "description", cfg.target.description);
  w.write("/target/r", r.grid.x, "m", "radii compared (the design's nodes within the target range)");
  w.write("/target/value", r.grid.target, "m",
          "target profile at /target/r (z, or thickness over the initial line)");
  w.write("/target/initial_z", r.grid.initial, "m", "the design's initial stock line at /target/r");
  w.write_scalar("/target/volume", r.grid.volume_m3, "m^3", "target thickness revolved over the range");
  w.write("/target/source_r", cfg.target.r, "m", "the target as read");
  w.write("/target/source_value", cfg.target.value, "m", "the target as read");

  // result
  const auto K = r.best.size();
  std::vector<double> ang, circ, mass;
  for (const auto& ring : r.best)
    ang.push_back(ring.chute_angle_deg), circ.push_back(ring.circles),
        mass.push_back(ring.mass_per_circle_kg);
  w.write("/result/chute_angle_deg", ang, "deg", "best program: chute angle per ring, in charging order");
  w.write("/result/circles", circ, "1", "best program: circles per ring");
  w.write("/result/mass_per_circle_kg", mass, "kg", "best program: mass per circle per ring");
  w.write_scalar("/result/error", r.best_error, vol ? "1" : "m", "objective of the best program");
  w.write_scalar("/result/accept", cfg.objective.accept, vol ? "1" : "m", "objective.accept");
  w.write_string("/result/program_toml", program, "the best program as [[charging.rings]]");
  w.write_string("/result/growth_config", growth_config, "a growth config that charges the best program");
  w.write_string("/result/summary", describe(r.best), "the best program in words");
  w.attr("/result", "rings", static_cast<std::int64_t>(K));
  w.attr("/result", "evaluations", static_cast<std::int64_t>(r.history.records.size()));
  w.attr("/result", "evaluations_computed", static_cast<std::int64_t>(r.evaluations));
  w.attr("/result", "evaluations_replayed", static_cast<std::int64_t>(r.replayed));
  w.write_scalar("/result/wall_time", r.wall_s, "s", "wall time of this invocation");
  if (!r.warnings.empty()) w.write_strings("/result/warnings", r.warnings, "warnings of the design");

  // predicted stock lines of the best program
  const growth::StockLine init = initial_line(cfg);
  w.write("/prediction/initial/stock_line_r", init.r, "m", "initial stock line");
  w.write("/prediction/initial/stock_line_z", init.z, "m", "initial stock line");
  for (std::size_t k = 0; k < r.prediction.circles.size(); ++k) {
    const auto& c = r.prediction.circles[k];
    const std::string b = "/prediction/circles/" + circle_name(k) + "/";
    w.write(b + "stock_line_r", c.line.r, "m", "radius");
    w.write(b + "stock_line_z", c.line.z, "m", "stock line after this circle");
    w.write_scalar(b + "chute_angle_deg", c.chute_angle_deg, "deg", "chute angle of this circle");
    w.write_scalar(b + "mass_kg", c.mass_kg, "kg", "mass charged in this circle");
    w.write_scalar(b + "landing_r_centroid", c.landing[1].r, "m", "centroid landing radius");
  }

  // candidates and identifiability
  const std::size_t n = r.candidates.size();
  std::size_t kmax = 0;
  for (const auto& c : r.candidates) kmax = std::max(kmax, c.program.size());
  std::vector<double> ca(n * kmax, std::nan("")), cc(n * kmax, std::nan("")), cm(n * kmax, std::nan("")), ce,
      cme;
  std::vector<std::int64_t> cr, cs, cl;
  std::vector<std::string> stage, text;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& c = r.candidates[i];
    for (std::size_t k = 0; k < c.program.size(); ++k) {
      ca[i * kmax + k] = c.program[k].chute_angle_deg;
      cc[i * kmax + k] = c.program[k].circles;
      cm[i * kmax + k] = c.program[k].mass_per_circle_kg;
    }
    ce.push_back(c.error), cme.push_back(c.measure);
    cr.push_back(static_cast<std::int64_t>(c.program.size()));
    cs.push_back(static_cast<int>(c.status));
    cl.push_back(c.cluster);
    stage.push_back(c.stage);
    text.push_back(describe(c.program));
  }
  w.write("/candidates/chute_angle_deg", ca, "deg",
          "polished programs (best first): angle per ring (NaN past its rings)", {n, kmax});
  w.write("/candidates/circles", cc, "1", "circles per ring", {n, kmax});
  w.write("/candidates/mass_per_circle_kg", cm, "kg", "mass per circle per ring", {n, kmax});
  w.write("/candidates/error", ce, "1", "objective");
  w.write("/candidates/measure", cme, vol ? "1" : "m", "raw measure");
  w.write("/candidates/rings", cr, "1", "rings");
  w.write("/candidates/status", cs, "1", "0 feasible, 1 constraint violated, 2 model failed");
  w.write("/candidates/cluster", cl, "1",
          "identifiability cluster of programs within best + tolerance (-1: not within tolerance)");
  w.write_strings("/candidates/stage", stage, "the stage that produced it");
  w.write_strings("/candidates/program", text, "the program in words");
  const auto& id = r.identifiability;
  w.attr("/identifiability", "equivalent", static_cast<std::int64_t>(id.equivalent));
  w.attr("/identifiability", "distinct", static_cast<std::int64_t>(id.distinct));
  w.attr("/identifiability", "unique", static_cast<std::int64_t>(id.unique ? 1 : 0));
  w.attr("/identifiability", "summary", id.summary);
  w.write_scalar("/identifiability/tolerance", cfg.identifiability.tolerance, vol ? "1" : "m",
                 "programs within best + tolerance give the same profile");
  w.write("/identifiability/angle_min_deg", id.spread.angle_min_deg, "deg", "spread over distinct programs");
  w.write("/identifiability/angle_max_deg", id.spread.angle_max_deg, "deg", "spread over distinct programs");
  w.write("/identifiability/circles_min", id.spread.circles_min, "1", "spread over distinct programs");
  w.write("/identifiability/circles_max", id.spread.circles_max, "1", "spread over distinct programs");
  w.write("/identifiability/mass_min_kg", id.spread.mass_min_kg, "kg", "spread over distinct programs");
  w.write("/identifiability/mass_max_kg", id.spread.mass_max_kg, "kg", "spread over distinct programs");
}

}  // namespace stockline::design
