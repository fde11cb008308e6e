#include "stockline/growth/results_io.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "stockline/core/charging_result.hpp"
#include "stockline/core/errors.hpp"

namespace stockline::growth {

namespace {

std::string circle_name(std::size_t k) {
  char b[24];
  std::snprintf(b, sizeof b, "%03zu", k + 1);
  return b;
}

const char* const kLine[3] = {"lower", "centroid", "upper"};

}  // namespace

void write_growth(core::H5Writer& w, const GrowthConfig& cfg, const GrowthResult& r) {
  const GrowthSetup& g = cfg.setup;
  w.attr("/", "kind", std::string("growth"));
  w.attr("/", "name", cfg.name);
  w.attr("/", "throat_radius_m", g.throat_radius_m);
  w.attr("/", "stock_line_depth_m", g.stock_line_depth_m);
  w.attr("/", "bulk_density_kg_per_m3", g.bulk_density);
  w.attr("/", "phi0_deg", g.phi0_deg);
  w.attr("/", "length_scale", g.length_scale);
  w.attr("/", "angle_ceiling_deg", g.ceiling_deg);
  w.attr("/", "law_source", cfg.law_origin + (cfg.law.source.empty() ? "" : " (" + cfg.law.source + ")"));
  w.attr("/", "coefficients", cfg.coefficients);
  w.attr("/", "edges", std::string(g.edges == EdgeSource::kDem ? "dem" : "stream"));
  w.attr("/", "normal_load", std::string(normal_load_name(g.chute.normal_load)));
  w.attr("/", "n_circles", static_cast<std::int64_t>(g.program.size()));
  std::vector<std::string> names;
  for (const auto& run : r.runs) names.push_back(run.model);
  w.write_strings("/models_run", names, "models in this file, in run order");

  w.write("/initial/stock_line_r", r.initial.r, "m", "initial stock line: radius");
  w.write("/initial/stock_line_z", r.initial.z, "m", "initial stock line: height (0 = base level)");

  const std::size_t n = g.program.size();
  std::vector<std::int64_t> ring(n);
  std::vector<double> angle(n), mass(n), vset(n);
  for (std::size_t k = 0; k < n; ++k) {
    ring[k] = g.program[k].ring + 1;
    angle[k] = g.program[k].chute_angle_deg;
    mass[k] = g.program[k].mass_kg;
    vset[k] = g.program[k].mass_kg / g.bulk_density;
  }
  w.write("/program/ring", ring, "1", "ring of each circle (1-based)");
  w.write("/program/chute_angle", angle, "deg", "chute inclination from the vertical, per circle");
  w.write("/program/mass_charged", mass, "kg", "mass charged per circle");
  w.write("/program/set_volume", vset, "m^3", "set volume per circle, m / rho_bulk");
  std::vector<double> a_in, b_in, a_out, b_out;
  for (const auto& l : g.ring_laws) {
    a_in.push_back(l.inner.a), b_in.push_back(l.inner.b), a_out.push_back(l.outer.a),
        b_out.push_back(l.outer.b);
  }
  w.write("/program/law_a_in", a_in, "deg/m^2", "inner law a per ring (Eq. 9, law scale)");
  w.write("/program/law_b_in", b_in, "deg/m", "inner law b per ring");
  w.write("/program/law_a_out", a_out, "deg/m^2", "outer law a per ring");
  w.write("/program/law_b_out", b_out, "deg/m", "outer law b per ring");

  for (const auto& run : r.runs) {
    const std::string mb = "/models/" + run.model;
    std::vector<double> phi_in, phi_out, h, hl, vol, vs, err, rise, rc;
    for (std::size_t k = 0; k < run.circles.size(); ++k) {
      const CircleResult& c = run.circles[k];
      const std::string b = mb + "/circles/" + circle_name(k) + "/";
      w.write(b + "stock_line_r", c.line.r, "m", "stock line after this circle: radius");
      w.write(b + "stock_line_z", c.line.z, "m", "stock line after this circle: height");
      w.write_scalar(b + "rise", c.rise, "m", "common rise s of the landing points along their flow lines");
      w.write_scalar(b + "packing_height", c.packing_height, "m", "packing height h (model scale)");
      w.write_scalar(b + "packing_height_law", c.packing_height_law, "m",
                     "packing height at the law's scale");
      w.write_scalar(b + "phi_in", c.phi_in_deg, "deg", "inner repose angle");
      w.write_scalar(b + "phi_out", c.phi_out_deg, "deg", "outer repose angle");
      w.write_scalar(b + "volume", c.volume, "m^3",
                     "achieved volume between this and the previous stock line");
      w.write_scalar(b + "set_volume", c.set_volume, "m^3", "set volume m / rho_bulk");
      w.write_scalar(b + "mass_charged", c.mass_kg, "kg", "mass charged in this circle");
      w.write_scalar(b + "exit_speed", c.exit_speed, "m/s", "chute exit speed v_c");
      w.write_scalar(b + "chute_angle", c.chute_angle_deg, "deg", "chute inclination from the vertical");
      std::vector<std::int64_t> clipped;
      for (int j = 0; j < 3; ++j) {
        const std::string l = kLine[j];
        w.write_scalar(b + "landing_r_" + l, c.landing[j].r, "m",
                       "landing point of the flow line on the previous line");
        w.write_scalar(b + "landing_z_" + l, c.landing[j].z, "m", "");
        w.write_scalar(b + "moved_r_" + l, c.moved[j].r, "m", "landing point after the rise");
        w.write_scalar(b + "moved_z_" + l, c.moved[j].z, "m", "");
        w.write(b + "flow_" + l + "_r", c.flow_r[j], "m", "flow line from the chute tip: radius");
        w.write(b + "flow_" + l + "_z", c.flow_z[j], "m", "flow line from the chute tip: height");
        clipped.push_back(c.clipped[j] ? 1 : 0);
      }
      w.write_scalar(b + "fallback", c.fallback ? 1.0 : 0.0, "1",
                     "1 when the model's fallback (one-line heap) solved this circle");
      w.write(b + "clipped", clipped, "1", "1 where the lower/centroid/upper line was clipped at the wall");
      w.write_scalar(b + "negative_rise", c.negative_rise ? 1.0 : 0.0, "1",
                     "1 when the solved rise is negative: the heap sits below the landing points (a spill)");
      w.write_scalar(b + "reaches_wall", c.reaches_wall ? 1.0 : 0.0, "1",
                     "1 when this circle's material reaches the throat wall (or a line was clipped there)");
      phi_in.push_back(c.phi_in_deg), phi_out.push_back(c.phi_out_deg), h.push_back(c.packing_height);
      hl.push_back(c.packing_height_law), vol.push_back(c.volume), vs.push_back(c.set_volume);
      err.push_back((c.volume - c.set_volume) / c.set_volume), rise.push_back(c.rise),
          rc.push_back(c.landing[1].r);
    }
    w.write(mb + "/phi_in", phi_in, "deg", "inner repose angle per circle");
    w.write(mb + "/phi_out", phi_out, "deg", "outer repose angle per circle");
    w.write(mb + "/packing_height", h, "m", "packing height per circle (model scale)");
    w.write(mb + "/packing_height_law", hl, "m", "packing height per circle (law scale)");
    w.write(mb + "/volume", vol, "m^3", "achieved volume per circle");
    w.write(mb + "/set_volume", vs, "m^3", "set volume per circle");
    w.write(mb + "/volume_error", err, "1", "(V - V_k) / V_k per circle");
    w.write(mb + "/rise", rise, "m", "rise s per circle");
    w.write(mb + "/landing_r_centroid", rc, "m", "centroid landing radius per circle");
  }
}

std::map<std::string, StockLineSet> read_growth_models(const std::filesystem::path& file,
                                                       std::vector<std::string>* order) {
  core::H5Reader h(file);
  const std::string kind = h.has_attr("/", "kind") ? h.attr_string("/", "kind") : "";
  if (kind != "growth")
    throw core::InputError(file.string() +
                           ": expected a `growth` result (stockline growth), found kind = \"" + kind + "\"");
  std::map<std::string, StockLineSet> out;
  std::vector<std::string> names = h.exists("/models_run") ? h.strings("/models_run") : h.list("/models");
  const double rho =
      h.has_attr("/", "bulk_density_kg_per_m3") ? h.attr_double("/", "bulk_density_kg_per_m3") : 0.0;
  for (const auto& m : names) {
    StockLineSet s;
    s.kind = "growth";
    s.file = file;
    s.bulk_density = rho;
    s.initial_r = h.doubles("/initial/stock_line_r");
    s.initial_z = h.doubles("/initial/stock_line_z");
    const std::string base = "/models/" + m + "/circles";
    for (const auto& c : h.list(base)) {
      CircleLine l;
      l.r = h.doubles(base + "/" + c + "/stock_line_r");
      l.z = h.doubles(base + "/" + c + "/stock_line_z");
      l.mass_kg = h.scalar(base + "/" + c + "/mass_charged");
      const std::string nr = base + "/" + c + "/negative_rise", rw = base + "/" + c + "/reaches_wall";
      if (h.exists(nr) && h.scalar(nr) > 0.5) l.flags |= 1;
      if (h.exists(rw) && h.scalar(rw) > 0.5) l.flags |= 2;
      s.circles.push_back(std::move(l));
    }
    out[m] = std::move(s);
  }
  if (order) *order = names;
  return out;
}

StockLineSet read_charging_lines(const std::filesystem::path& file) {
  const core::ChargingResultFile f = core::read_charging(file);
  StockLineSet s;
  s.kind = "charging";
  s.file = file;
  if (f.bulk_density_kg_per_m3) s.bulk_density = *f.bulk_density_kg_per_m3;
  // A DEM run of a sector charges sector_deg / 360 of the ring: its masses are scaled to the full ring, which
  // is what the axisymmetric model and Eq. 16 (2 pi r) describe.
  s.sector_factor = f.ring_factor();
  s.short_of_request = f.short_of_request();
  s.initial_r = f.initial_r;
  s.initial_z = f.initial_z;
  for (const auto& c : f.circles) {
    if (!c.has_stock_line())
      throw core::InputError(file.string() + ": /circles/" + c.name + "/ lacks stock_line_r or stock_line_z");
    CircleLine l;
    l.r = c.stock_line_r;
    l.z = c.stock_line_z;
    if (c.mass_charged_kg) l.mass_kg = s.sector_factor * *c.mass_charged_kg;
    s.circles.push_back(std::move(l));
  }
  if (s.circles.empty()) throw core::InputError(file.string() + ": /circles is empty");
  return s;
}

}  // namespace stockline::growth
