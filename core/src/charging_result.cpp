#include "stockline/core/charging_result.hpp"

#include <cmath>
#include <cstdio>

#include "stockline/core/errors.hpp"

namespace stockline::core {

double ChargingResultFile::ring_factor() const { return sector_deg ? 360.0 / *sector_deg : 1.0; }

std::string ChargingResultFile::short_of_request() const {
  const auto done = static_cast<std::int64_t>(circles.size());
  if (!circles_requested || *circles_requested <= done) return "";
  std::string s =
      "charged " + std::to_string(done) + " of " + std::to_string(*circles_requested) + " circles";
  if (stop_reason == "heap_at_chute") {
    s += ": circle " + (stop_circle ? std::to_string(*stop_circle) : std::to_string(done + 1)) +
         " could not be charged (the heap reached the chute's release region";
    if (stop_heap_top_mm && stop_release_z_min_mm) {
      char b[96];
      std::snprintf(b, sizeof b, ": %.1f mm against its bottom at %.1f mm", *stop_heap_top_mm,
                    *stop_release_z_min_mm);
      s += b;
    }
    s += ")";
  } else if (!status.empty() && status != "ok") {
    s += " (status " + status + ")";
  }
  return s;
}

namespace {

// The scalar datasets of a circle group (/circles/NNN/<name>), in the order they are written: one list for
// the writer and the reader.
struct CircleScalar {
  std::optional<double> ChargingCircle::*field;
  const char* name;
  const char* units;
  const char* description;
};
constexpr CircleScalar kCircleScalars[] = {
    {&ChargingCircle::phi_in_deg, "phi_in", "deg", "inner repose angle (least-squares flank fit)"},
    {&ChargingCircle::phi_out_deg, "phi_out", "deg", "outer repose angle (least-squares flank fit)"},
    {&ChargingCircle::packing_height_m, "packing_height", "m", "packing height (apex above the initial bed)"},
    {&ChargingCircle::r_apex_m, "r_apex", "m", "radius of the apex"},
    {&ChargingCircle::mass_charged_kg, "mass_charged", "kg",
     "mass charged in this circle (simulated sector)"},
    {&ChargingCircle::landing_r_lower_m, "landing_r_lower", "m",
     "lower edge: mass fraction 3 % (inner side)"},
    {&ChargingCircle::landing_r_centroid_m, "landing_r_centroid", "m", "radius of the maximum mass fraction"},
    {&ChargingCircle::landing_r_upper_m, "landing_r_upper", "m",
     "upper edge: mass fraction 3 % (outer side)"},
    {&ChargingCircle::apparent_volume_m3, "apparent_volume", "m^3",
     "volume between this and the previous stock line over the simulated sector"},
    {&ChargingCircle::wall_time_s, "wall_time", "s", "wall time of this circle"},
    {&ChargingCircle::simulated_time_s, "simulated_time", "s",
     "simulated time of this circle (charge + settle)"},
    {&ChargingCircle::particles, "particles", "1", "particles in the bed after this circle"},
    {&ChargingCircle::chute_angle_deg, "chute_angle", "deg",
     "chute angle of this circle (multi-ring program)"},
};

void put(H5Writer& w, const std::string& path, const std::optional<double>& v, std::string_view units,
         std::string_view description) {
  if (v) w.write_scalar(path, *v, units, description);
}
void put(H5Writer& w, const std::string& path, const std::vector<double>& v, std::string_view units,
         std::string_view description) {
  if (!v.empty()) w.write(path, v, units, description);
}
void put_attr(H5Writer& w, const std::string& name, const std::optional<double>& v) {
  if (v) w.attr("/", name, *v);
}

}  // namespace

void write_charging(H5Writer& w, const ChargingResultFile& r) {
  w.attr("/", "kind", std::string("charging"));
  w.attr("/", "case_name", r.case_name);
  w.attr("/", "fidelity", r.fidelity);
  put_attr(w, "phi0_deg", r.phi0_deg);
  put_attr(w, "theta_ch_deg", r.theta_ch_deg);
  put_attr(w, "stock_line_depth_m", r.stock_line_depth_m);
  put_attr(w, "throat_radius_m", r.throat_radius_m);
  put_attr(w, "bulk_density_kg_per_m3", r.bulk_density_kg_per_m3);
  put_attr(w, "length_scale", r.length_scale);
  put_attr(w, "sector_deg", r.sector_deg);
  w.attr("/", "side", r.side);
  w.attr("/", "feed_mode", r.feed_mode);
  w.attr("/", "contact_from", r.contact_from);
  w.attr("/", "status", r.status);
  w.attr("/", "status_message", r.status_message);
  if (r.circles_done) w.attr("/", "circles_done", *r.circles_done);
  if (r.circles_requested) w.attr("/", "circles_requested", *r.circles_requested);
  if (!r.stop_reason.empty()) w.attr("/", "stop_reason", r.stop_reason);
  if (r.stop_circle) w.attr("/", "stop_circle", *r.stop_circle);
  put_attr(w, "stop_heap_top_mm", r.stop_heap_top_mm);
  put_attr(w, "stop_heap_r_mm", r.stop_heap_r_mm);
  put_attr(w, "stop_release_z_min_mm", r.stop_release_z_min_mm);
  put_attr(w, "stop_release_z_max_mm", r.stop_release_z_max_mm);
  put_attr(w, "stop_release_r_mm", r.stop_release_r_mm);
  put_attr(w, "stop_chute_tip_z_mm", r.stop_chute_tip_z_mm);
  if (r.rings) w.attr("/", "rings", *r.rings);
  if (r.monitor_radial) w.attr("/", "monitor_radial", *r.monitor_radial);
  if (r.monitor_circumferential) w.attr("/", "monitor_circumferential", *r.monitor_circumferential);
  if (!r.monitor_cell_height.empty()) w.attr("/", "monitor_cell_height", r.monitor_cell_height);
  if (!r.landing_method.empty()) w.attr("/", "landing_method", r.landing_method);
  put_attr(w, "landing_edge_fraction", r.landing_edge_fraction);
  put(w, "/contact/particle_particle", r.contact_particle_particle, "1",
      "coke-coke e, mu_s, mu_r, eta_r used");
  put(w, "/contact/particle_wall", r.contact_particle_wall, "1", "coke-wall e, mu_s, mu_r, eta_r used");
  put(w, "/initial/stock_line_r", r.initial_r, "m", "stock line before the first circle: radius");
  put(w, "/initial/stock_line_z", r.initial_z, "m", "stock line before the first circle: height");
  put(w, "/radial_bins_r", r.radial_bins_r, "m", "centres of the radial monitor columns");
  put(w, "/chute/v_c", r.chute_v_c, "m/s", "closed-form chute exit speed");
  put(w, "/chute/rho_t", r.chute_rho_t, "m", "release radius");
  put(w, "/chute/z_t", r.chute_z_t, "m", "release height above the initial bed");
  put(w, "/wall_time", r.wall_time_s, "s", "wall time of the whole run");
  put(w, "/dt", r.dt_s, "s", "time step");
  for (std::size_t k = 0; k < r.circles.size(); ++k) {
    const ChargingCircle& c = r.circles[k];
    char g[32];
    std::snprintf(g, sizeof g, "/circles/%03zu/", k + 1);
    const std::string p(g);
    put(w, p + "stock_line_r", c.stock_line_r, "m", "stock line after this circle: radius");
    put(w, p + "stock_line_z", c.stock_line_z, "m",
        "stock line after this circle: height above the initial bed");
    put(w, p + "mass_fraction", c.mass_fraction, "1", "radial mass fraction of this circle's material");
    for (const CircleScalar& q : kCircleScalars) put(w, p + q.name, c.*q.field, q.units, q.description);
  }
}

namespace {

class Reading {
 public:
  explicit Reading(const std::filesystem::path& f) : h(f), name(f.string()) {}
  H5Reader h;
  std::string name;

  [[noreturn]] void fail(const std::string& what) const { throw InputError(name + ": " + what); }
  void check_units(const std::string& p, const std::string& unit) const {
    if (!h.has_attr(p, "units")) return;
    const std::string u = h.units(p);
    if (u != unit)
      fail("dataset " + p + " has units '" + u + "', expected '" + unit + "'" +
           (unit == "m" ? " (heights must be in metres)" : ""));
  }
  std::optional<double> scalar(const std::string& p, const std::string& unit) const {
    if (!h.exists(p)) return std::nullopt;
    check_units(p, unit);
    return h.scalar(p);
  }
  std::vector<double> array(const std::string& p, const std::string& unit) const {
    if (!h.exists(p)) return {};
    check_units(p, unit);
    return h.doubles(p);
  }
  std::optional<double> attr(const std::string& a) const {
    if (!h.has_attr("/", a)) return std::nullopt;
    return h.attr_double("/", a);
  }
  std::string text(const std::string& a) const { return h.has_attr("/", a) ? h.attr_string("/", a) : ""; }
  std::optional<std::int64_t> count(const std::string& a) const {
    if (!h.has_attr("/", a)) return std::nullopt;
    return static_cast<std::int64_t>(std::llround(h.attr_double("/", a)));
  }
  // (r, z) of a stock line: same length, at least 2 points, radii finite and strictly increasing.
  void check_line(const std::string& where, const std::vector<double>& r,
                  const std::vector<double>& z) const {
    if (r.empty() && z.empty()) return;
    if (r.size() != z.size() || r.size() < 2)
      fail(where + "stock_line_r and _z differ in length or are too short");
    for (std::size_t i = 1; i < r.size(); ++i)
      if (!(r[i] > r[i - 1])) fail(where + "stock_line_r is not strictly increasing");
  }
};

}  // namespace

ChargingResultFile read_charging(const std::filesystem::path& file) {
  Reading in(file);
  const H5Reader& h = in.h;
  const std::string kind = h.has_attr("/", "kind") ? h.attr_string("/", "kind") : "";
  if (kind != "charging")
    in.fail("expected a DEM `charging` result (root attribute kind = \"charging\"), found kind = \"" + kind +
            "\"");
  ChargingResultFile r;
  r.file = file;
  r.case_name = in.text("case_name");
  r.fidelity = in.text("fidelity");
  r.side = in.text("side");
  r.feed_mode = in.text("feed_mode");
  r.contact_from = in.text("contact_from");
  r.status = in.text("status");
  r.status_message = in.text("status_message");
  r.phi0_deg = in.attr("phi0_deg");
  r.theta_ch_deg = in.attr("theta_ch_deg");
  r.stock_line_depth_m = in.attr("stock_line_depth_m");
  r.throat_radius_m = in.attr("throat_radius_m");
  r.bulk_density_kg_per_m3 = in.attr("bulk_density_kg_per_m3");
  r.length_scale = in.attr("length_scale");
  r.sector_deg = in.attr("sector_deg");
  if (r.sector_deg && !(*r.sector_deg > 0.0 && *r.sector_deg <= 360.0))
    in.fail("root attribute sector_deg = " + std::to_string(*r.sector_deg) + " is outside (0, 360]");
  r.circles_done = in.count("circles_done");
  r.circles_requested = in.count("circles_requested");
  r.stop_reason = in.text("stop_reason");
  r.stop_circle = in.count("stop_circle");
  r.stop_heap_top_mm = in.attr("stop_heap_top_mm");
  r.stop_heap_r_mm = in.attr("stop_heap_r_mm");
  r.stop_release_z_min_mm = in.attr("stop_release_z_min_mm");
  r.stop_release_z_max_mm = in.attr("stop_release_z_max_mm");
  r.stop_release_r_mm = in.attr("stop_release_r_mm");
  r.stop_chute_tip_z_mm = in.attr("stop_chute_tip_z_mm");
  r.rings = in.count("rings");
  r.monitor_radial = in.count("monitor_radial");
  r.monitor_circumferential = in.count("monitor_circumferential");
  r.monitor_cell_height = in.text("monitor_cell_height");
  r.landing_method = in.text("landing_method");
  r.landing_edge_fraction = in.attr("landing_edge_fraction");
  r.contact_particle_particle = in.array("/contact/particle_particle", "1");
  r.contact_particle_wall = in.array("/contact/particle_wall", "1");
  r.initial_r = in.array("/initial/stock_line_r", "m");
  r.initial_z = in.array("/initial/stock_line_z", "m");
  in.check_line("/initial/", r.initial_r, r.initial_z);
  r.radial_bins_r = in.array("/radial_bins_r", "m");
  r.chute_v_c = in.scalar("/chute/v_c", "m/s");
  r.chute_rho_t = in.scalar("/chute/rho_t", "m");
  r.chute_z_t = in.scalar("/chute/z_t", "m");
  r.wall_time_s = in.scalar("/wall_time", "s");
  r.dt_s = in.scalar("/dt", "s");
  if (!h.exists("/circles")) in.fail("no group /circles");
  for (const auto& n : h.list("/circles")) {
    const std::string b = "/circles/" + n + "/";
    ChargingCircle c;
    c.name = n;
    c.stock_line_r = in.array(b + "stock_line_r", "m");
    c.stock_line_z = in.array(b + "stock_line_z", "m");
    in.check_line(b, c.stock_line_r, c.stock_line_z);
    c.mass_fraction = in.array(b + "mass_fraction", "1");
    if (!c.mass_fraction.empty() && !r.radial_bins_r.empty() &&
        c.mass_fraction.size() != r.radial_bins_r.size())
      in.fail(b + "mass_fraction has " + std::to_string(c.mass_fraction.size()) +
              " values, /radial_bins_r has " + std::to_string(r.radial_bins_r.size()));
    for (const CircleScalar& q : kCircleScalars) c.*q.field = in.scalar(b + q.name, q.units);
    r.circles.push_back(std::move(c));
  }
  return r;
}

}  // namespace stockline::core
