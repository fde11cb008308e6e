#include "stockline/fit/inputs.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "stockline/core/charging_result.hpp"
#include "stockline/core/config.hpp"
#include "stockline/core/errors.hpp"
#include "stockline/core/format.hpp"
#include "stockline/core/store.hpp"

namespace stockline::fit {

using core::InputError;

const std::vector<std::string>& csv_columns() {
  static const std::vector<std::string> c = {"case",        "phi0_deg",  "theta_ch_deg", "depth_m",
                                             "h_m",         "h",         "h_unit",       "phi_in_deg",
                                             "phi_out_deg", "weight_in", "weight_out",   "circle"};
  return c;
}

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream is(line);
  while (std::getline(is, cur, ',')) out.push_back(trim(cur));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::string nearest(const std::string& name, const std::vector<std::string>& known) {
  std::string best;
  std::size_t bd = 1000;
  for (const auto& k : known) {
    const std::size_t d = core::edit_distance(name, k);
    if (d < bd) bd = d, best = k;
  }
  return bd <= 3 ? best : "";
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// A number from a CSV cell; empty cells give nullopt.
std::optional<double> cell_number(const std::string& cell, const std::string& at, const std::string& col) {
  if (cell.empty()) return std::nullopt;
  double v = 0.0;
  const char* b = cell.data();
  const char* e = b + cell.size();
  auto [p, ec] = std::from_chars(b, e, v);
  std::string low = cell;
  std::transform(low.begin(), low.end(), low.begin(), [](unsigned char c) { return std::tolower(c); });
  if (low.find("nan") != std::string::npos || low.find("inf") != std::string::npos)
    throw InputError(at + ": column '" + col + "': '" + cell +
                     "' is not a finite number (leave the cell empty if the flank was not measured)");
  if (ec != std::errc() || p != e)
    throw InputError(at + ": column '" + col + "': '" + cell + "' is not a number");
  if (!std::isfinite(v))
    throw InputError(at + ": column '" + col + "': '" + cell + "' is not a finite number");
  return v;
}

std::string fmt(double v) { return core::format_g(v); }

}  // namespace

std::vector<CaseData> read_csv(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot open (no such file or not readable)");
  const std::string fname = file.string();
  std::string line;
  int lineno = 0;
  std::vector<std::string> header;
  std::map<std::string, std::size_t> col;
  std::vector<CaseData> cases;
  std::map<std::string, std::size_t> index;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::string at = fname + ":" + std::to_string(lineno);
    if (t.find('\0') != std::string::npos) throw InputError(at + ": binary data, not a CSV table");
    if (header.empty()) {
      header = split(t);
      for (std::size_t i = 0; i < header.size(); ++i) {
        const std::string& h = header[i];
        if (std::find(csv_columns().begin(), csv_columns().end(), h) == csv_columns().end()) {
          const std::string n = nearest(h, csv_columns());
          std::string msg = at + ": unknown column '" + h + "'";
          if (h == "h_mm" || h == "h_cm" || h == "h_km")
            msg += ": heights must be in metres (column h_m)";
          else if (!n.empty())
            msg += " (did you mean '" + n + "'?)";
          throw InputError(msg + "; known columns: " + join(csv_columns()));
        }
        if (col.count(h)) throw InputError(at + ": column '" + h + "' appears twice");
        col[h] = i;
      }
      for (const char* need : {"case", "phi0_deg", "theta_ch_deg", "phi_in_deg", "phi_out_deg"})
        if (!col.count(need))
          throw InputError(at + ": missing column '" + std::string(need) + "' (header: " + join(header) +
                           ")");
      const bool hm = col.count("h_m") > 0, hh = col.count("h") > 0;
      if (hm && hh)
        throw InputError(at + ": give the height once: column 'h_m' or columns 'h' + 'h_unit', not both");
      if (!hm && !hh)
        throw InputError(at + ": missing height column: 'h_m' (metres) or 'h' with a unit column 'h_unit'");
      if (hh && !col.count("h_unit"))
        throw InputError(
            at + ": column 'h' needs a unit: add a column 'h_unit' (value m) or name the column 'h_m'");
      if (hm && col.count("h_unit"))
        throw InputError(at + ": column 'h_unit' is only used with column 'h' (h_m is in metres)");
      continue;
    }
    const std::vector<std::string> cells = split(t);
    if (cells.size() != header.size())
      throw InputError(at + ": " + std::to_string(cells.size()) + " cells, the header has " +
                       std::to_string(header.size()) + " columns");
    auto cellof = [&](const std::string& c) -> std::string {
      return col.count(c) ? cells[col.at(c)] : std::string();
    };
    auto required = [&](const std::string& c) -> double {
      auto v = cell_number(cellof(c), at, c);
      if (!v) throw InputError(at + ": column '" + c + "' is empty");
      return *v;
    };
    const std::string name = cellof("case");
    if (name.empty()) throw InputError(at + ": column 'case' is empty");
    CaseParams p;
    p.phi0_deg = required("phi0_deg");
    p.theta_ch_deg = required("theta_ch_deg");
    if (!(p.phi0_deg > 0.0 && p.phi0_deg < 90.0))
      throw InputError(at + ": column 'phi0_deg': " + fmt(p.phi0_deg) + " is not an angle in (0, 90) deg");
    if (!(p.theta_ch_deg >= 0.0 && p.theta_ch_deg < 90.0))
      throw InputError(at + ": column 'theta_ch_deg': " + fmt(p.theta_ch_deg) +
                       " is not an angle in [0, 90) deg");
    if (col.count("depth_m")) {
      p.depth_m = required("depth_m");
      if (!(p.depth_m > 0.0))
        throw InputError(at + ": column 'depth_m': " + fmt(p.depth_m) + " must be > 0 m");
    }
    double h = 0.0;
    if (col.count("h_m")) {
      h = required("h_m");
    } else {
      const std::string unit = cellof("h_unit");
      if (unit != "m")
        throw InputError(at + ": column 'h_unit': heights must be in metres ('m'), found '" + unit +
                         "'; convert the heights to metres");
      h = required("h");
    }
    if (!(h >= 0.0)) throw InputError(at + ": height " + fmt(h) + " m is negative");
    auto [it, fresh] = index.try_emplace(name, cases.size());
    if (fresh) {
      CaseData c;
      c.name = name;
      c.source = fname;
      c.where = at;
      c.params = p;
      cases.push_back(std::move(c));
    }
    CaseData& c = cases[it->second];
    auto differs = [](double x, double y) { return !(x == y || (std::isnan(x) && std::isnan(y))); };
    if (differs(c.params.phi0_deg, p.phi0_deg) || differs(c.params.theta_ch_deg, p.theta_ch_deg) ||
        differs(c.params.depth_m, p.depth_m))
      throw InputError(at + ": case '" + name + "' has different parameters here than at " + c.where +
                       " (phi0_deg, theta_ch_deg, depth_m must be the same on every line of a case)");
    const char* phicol[2] = {"phi_in_deg", "phi_out_deg"};
    const char* wcol[2] = {"weight_in", "weight_out"};
    for (int f = 0; f < 2; ++f) {
      auto phi = cell_number(cellof(phicol[f]), at, phicol[f]);
      if (!phi) continue;  // flank not measured on this line
      Point pt;
      pt.h_m = h;
      pt.phi_deg = *phi;
      pt.where = at;
      if (col.count(wcol[f])) {
        auto w = cell_number(cellof(wcol[f]), at, wcol[f]);
        if (w) {
          if (!(*w > 0.0))
            throw InputError(at + ": column '" + std::string(wcol[f]) + "': weight " + fmt(*w) +
                             " must be > 0");
          pt.weight = *w;
        }
      }
      c.flank[f].push_back(pt);
    }
  }
  if (header.empty()) throw InputError(fname + ": empty CSV file (no header line)");
  if (cases.empty()) throw InputError(fname + ": no data lines after the header");
  return cases;
}

CaseData read_charging_h5(const std::filesystem::path& file, bool skip_nonfinite) {
  const std::string fname = file.string();
  {
    core::H5Reader r(file);
    if (!r.has_attr("/", "kind"))
      throw InputError(fname + ": no root attribute 'kind'; not a stockline result file");
    const std::string kind = r.attr_string("/", "kind");
    if (kind != "charging")
      throw InputError(fname + ": kind '" + kind +
                       "' is not a charging result (refit reads kind 'charging' or CSV)");
  }
  const core::ChargingResultFile f = core::read_charging(file);
  auto attr = [&](const char* name, const std::optional<double>& v, bool required) -> double {
    if (!v) {
      if (required) throw InputError(fname + ": missing root attribute '" + std::string(name) + "'");
      return std::numeric_limits<double>::quiet_NaN();
    }
    if (!std::isfinite(*v))
      throw InputError(fname + ": root attribute '" + std::string(name) + "' is not finite");
    return *v;
  };
  CaseData c;
  c.source = fname;
  c.where = fname;
  c.name = f.case_name.empty() ? file.stem().string() : f.case_name;
  c.params.phi0_deg = attr("phi0_deg", f.phi0_deg, true);
  c.params.theta_ch_deg = attr("theta_ch_deg", f.theta_ch_deg, true);
  c.params.depth_m = attr("stock_line_depth_m", f.stock_line_depth_m, false);
  if (!std::isnan(c.params.depth_m) && !(c.params.depth_m > 0.0))
    throw InputError(fname + ": root attribute 'stock_line_depth_m' must be > 0 m");
  c.length_scale = attr("length_scale", f.length_scale, true);
  if (!(c.length_scale > 0.0)) throw InputError(fname + ": root attribute 'length_scale' must be > 0");
  for (const auto& ci : f.circles) {
    const std::string g = "/circles/" + ci.name;
    auto get = [&](const char* ds, const std::optional<double>& v) {
      if (!v) throw InputError(fname + ": missing dataset " + g + "/" + ds);
      if (!std::isfinite(*v) && !skip_nonfinite)
        throw InputError(fname + ": dataset " + g + "/" + ds + " is not finite (" + fmt(*v) +
                         "); --skip-nonfinite leaves such circles out");
      return *v;
    };
    const double h = get("packing_height", ci.packing_height_m) * c.length_scale;
    if (h < 0.0) throw InputError(fname + ": dataset " + g + "/packing_height is negative");
    const double pin = get("phi_in", ci.phi_in_deg), pout = get("phi_out", ci.phi_out_deg);
    const bool hok = std::isfinite(h);
    if (hok && std::isfinite(pin))
      c.flank[kInner].push_back({h, pin, 1.0, fname + ":" + g});
    else
      ++c.skipped;
    if (hok && std::isfinite(pout))
      c.flank[kOuter].push_back({h, pout, 1.0, fname + ":" + g});
    else
      ++c.skipped;
  }
  return c;
}

std::vector<CaseData> read_inputs(const std::vector<std::string>& files, bool skip_nonfinite) {
  std::vector<CaseData> all;
  if (files.empty()) throw InputError("no input files (give CSV tables or charging HDF5 files)");
  for (const auto& f : files) {
    const std::filesystem::path p(f);
    if (!std::filesystem::exists(p)) throw InputError(f + ": no such file");
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
    if (ext == ".csv") {
      for (auto& c : read_csv(p)) all.push_back(std::move(c));
    } else if (ext == ".h5" || ext == ".hdf5") {
      all.push_back(read_charging_h5(p, skip_nonfinite));
    } else {
      throw InputError(f + ": unknown input type '" + ext + "' (expected .csv or .h5/.hdf5)");
    }
  }
  for (std::size_t i = 0; i < all.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (all[i].name == all[j].name)
        throw InputError(all[i].where + ": case name '" + all[i].name + "' is also used at " + all[j].where +
                         " (case names must be unique)");
  return all;
}

}  // namespace stockline::fit
