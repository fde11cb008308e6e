#include "stockline/growth/validation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <sstream>

#include "stockline/core/errors.hpp"
#include "stockline/growth/volume_error.hpp"

namespace stockline::growth {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string circle_name(std::size_t k) {
  char b[24];
  std::snprintf(b, sizeof b, "%03zu", k + 1);
  return b;
}

std::string join(const std::vector<std::string>& v, const char* sep = " ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

// Revolved volume of b - a over the radial range both cover, on the finer of their grids: the apparent
// volume a circle added (exact for the piecewise-linear difference on the common nodes).
double increment_volume(const CircleLine& a, const CircleLine& b) {
  const auto x = common_nodes(a.r, b.r, 0);
  StockLine lo, hi;
  lo.r = hi.r = x;
  lo.z = interpolate(a.r, a.z, x);
  hi.z = interpolate(b.r, b.z, x);
  lo.refresh();
  hi.refresh();
  return revolved_volume(hi, lo);
}

// A run's line before its first circle: its /initial line, else flat z = 0 on its first circle's radii.
CircleLine ref_initial_of(const StockLineSet& s) {
  CircleLine i;
  if (!s.initial_r.empty()) {
    i.r = s.initial_r;
    i.z = s.initial_z;
  } else {
    i.r = s.circles.front().r;
    i.z.assign(i.r.size(), 0.0);
  }
  return i;
}

// Adds the errors of b against a for the first n circles to f: free run (line against line) and one-step
// (a's line k - 1 plus b's increment of circle k, against a's line k).
void accumulate_pair(FloorEstimate& f, const StockLineSet& a, const CircleLine& a_initial,
                     const StockLineSet& b, std::size_t n, std::size_t nodes) {
  const CircleLine b_initial = ref_initial_of(b);
  for (std::size_t k = 0; k < n; ++k) {
    const CircleLine& ap = k == 0 ? a_initial : a.circles[k - 1];
    const CircleLine& bp = k == 0 ? b_initial : b.circles[k - 1];
    f.free_run.enclosed[k] += enclosed_between(a.circles[k], b.circles[k], nodes);
    f.one_step.enclosed[k] += enclosed_between(a.circles[k], grafted(ap, bp, b.circles[k]), nodes);
  }
}

void scale_floor(FloorEstimate& f, double factor) {
  for (auto* c : {&f.free_run, &f.one_step})
    for (double& x : c->enclosed) x *= factor;
}

}  // namespace

double split_floor_scale(std::size_t n) {
  if (n < 2) throw core::InputError("split floor: an ensemble of at least two runs is needed");
  const double a = static_cast<double>(n / 2), b = static_cast<double>(n - n / 2);
  return std::sqrt((2.0 / static_cast<double>(n)) / (1.0 / a + 1.0 / b));
}

const char* to_string(VolumeReading v) { return v == VolumeReading::kCircle ? "circle" : "cumulative"; }

std::vector<double> Comparison::er(const std::vector<double>& volume) const {
  std::vector<double> out(enclosed.size(), kNaN);
  for (std::size_t k = 0; k < enclosed.size() && k < volume.size(); ++k) out[k] = enclosed[k] / volume[k];
  return out;
}

StockLineSet ensemble_mean(const std::vector<StockLineSet>& runs) {
  if (runs.empty()) throw core::InputError("validate: no DEM reference given");
  if (runs.size() == 1) return runs.front();
  StockLineSet m;
  m.kind = "charging";
  m.file = runs.front().file;
  m.sector_factor = 1.0;  // masses below are already full-ring masses
  std::size_t n = runs.front().circles.size();
  for (const auto& r : runs) n = std::min(n, r.circles.size());
  const double w = 1.0 / static_cast<double>(runs.size());
  using Lines = std::pair<const std::vector<double>*, const std::vector<double>*>;
  auto mean_line = [&](const std::function<Lines(const StockLineSet&)>& line_of) {
    const std::vector<double>& r0 = *line_of(runs.front()).first;
    CircleLine out;
    out.r = r0;
    out.z.assign(r0.size(), 0.0);
    for (const auto& run : runs) {
      const Lines l = line_of(run);
      const auto zi = interpolate(*l.first, *l.second, r0);
      for (std::size_t i = 0; i < r0.size(); ++i) out.z[i] += w * zi[i];
    }
    return out;
  };
  const bool initial =
      std::all_of(runs.begin(), runs.end(), [](const StockLineSet& s) { return !s.initial_r.empty(); });
  if (initial) {
    const CircleLine i = mean_line([](const StockLineSet& s) { return Lines{&s.initial_r, &s.initial_z}; });
    m.initial_r = i.r;
    m.initial_z = i.z;
  }
  double rho = 0.0;
  bool have_rho = true;
  for (const auto& r : runs) {
    have_rho = have_rho && r.bulk_density > 0.0;
    rho += w * r.bulk_density;
  }
  m.bulk_density = have_rho ? rho : 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    CircleLine c = mean_line([k](const StockLineSet& s) { return Lines{&s.circles[k].r, &s.circles[k].z}; });
    bool have_mass = true;
    for (const auto& r : runs) {
      have_mass = have_mass && r.circles[k].mass_kg > 0.0;
      c.mass_kg += w * r.circles[k].mass_kg;
    }
    if (!have_mass) c.mass_kg = 0.0;
    m.circles.push_back(std::move(c));
  }
  return m;
}

double enclosed_between(const CircleLine& a, const CircleLine& b, std::size_t nodes) {
  const auto x = common_nodes(a.r, b.r, nodes);
  return enclosed_volume(x, interpolate(a.r, a.z, x), interpolate(b.r, b.z, x));
}

CircleLine grafted(const CircleLine& a_previous, const CircleLine& b_previous, const CircleLine& b) {
  CircleLine out;
  out.r = a_previous.r;
  const auto bp = interpolate(b_previous.r, b_previous.z, out.r), bk = interpolate(b.r, b.z, out.r);
  out.z.resize(out.r.size());
  for (std::size_t i = 0; i < out.r.size(); ++i) out.z[i] = a_previous.z[i] + (bk[i] - bp[i]);
  return out;
}

std::vector<StockLine> one_step_previous(const StockLineSet& reference, double radius, std::size_t nodes) {
  std::vector<StockLine> out;
  if (reference.initial_r.empty())
    out.push_back(StockLine::flat(radius, nodes));
  else
    out.push_back(StockLine::resampled(reference.initial_r, reference.initial_z, radius, nodes));
  for (const auto& c : reference.circles) out.push_back(StockLine::resampled(c.r, c.z, radius, nodes));
  out.pop_back();  // the line after the last circle is the previous line of none
  return out;
}

Validation validate(const ValidationInputs& in) {
  Validation v;
  if (in.order.empty()) throw core::InputError("validate: the model file holds no model");
  for (const auto& r : in.reference_runs) v.reference_files.push_back(r.file.string());
  const StockLineSet ref = ensemble_mean(in.reference_runs);
  v.models = in.order;
  // A reference run that stopped short (charge.when_full) or holds fewer circles than another: the
  // reference mean, so every comparison, ends at its last circle.
  for (const auto& r : in.reference_runs) {
    if (!r.short_of_request.empty())
      v.warnings.push_back("reference " + r.file.string() + ": " + r.short_of_request +
                           "; the comparison covers at most its circles");
    if (r.circles.size() > ref.circles.size() && in.reference_runs.size() > 1)
      v.warnings.push_back("reference " + r.file.string() + " has " + std::to_string(r.circles.size()) +
                           " circles, another reference run only " + std::to_string(ref.circles.size()) +
                           ": the reference mean covers the first " + std::to_string(ref.circles.size()));
  }
  for (const auto& r : in.replica_runs)
    if (!r.short_of_request.empty())
      v.warnings.push_back("replica " + r.file.string() + ": " + r.short_of_request);
  std::size_t n = ref.circles.size();
  for (const auto& m : in.order) n = std::min(n, in.free_run.at(m).circles.size());
  v.circles = n;
  const StockLineSet& first = in.free_run.at(in.order.front());
  if (first.circles.size() != ref.circles.size()) {
    std::ostringstream w;
    w << "the model has " << first.circles.size() << " circles and the DEM " << ref.circles.size()
      << "; comparing the first " << n;
    v.warnings.push_back(w.str());
  }
  // V per circle: the DEM's charged mass / its own bulk density when every reference run has both.
  bool dem_volume = n > 0;
  for (const auto& r : in.reference_runs)
    dem_volume = dem_volume && r.bulk_density > 0.0 && r.circles.size() >= n &&
                 std::all_of(r.circles.begin(), r.circles.begin() + static_cast<std::ptrdiff_t>(n),
                             [](const CircleLine& c) { return c.mass_kg > 0.0; });
  v.volume_source = dem_volume ? "dem" : "model";
  const double wr = 1.0 / static_cast<double>(in.reference_runs.size());
  double cum = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double vm = first.circles[k].mass_kg / first.bulk_density;
    double vol = vm;
    if (dem_volume) {
      vol = 0.0;
      for (const auto& r : in.reference_runs) vol += wr * r.circles[k].mass_kg / r.bulk_density;
      if (std::abs(vol - vm) > 0.01 * vol) {
        std::ostringstream w;
        w << "circle " << k + 1 << ": the model charged " << vm << " m^3 and the DEM " << vol
          << " m^3 (more than 1 % apart): the comparison mixes different masses";
        v.warnings.push_back(w.str());
      }
    }
    v.charged_volume.push_back(vol);
    cum += vol;
    v.cumulative_volume.push_back(cum);
  }
  const CircleLine ref_initial = ref_initial_of(ref);
  auto ref_previous = [&](std::size_t k) -> const CircleLine& {
    return k == 0 ? ref_initial : ref.circles[k - 1];
  };
  v.reference.assign(ref.circles.begin(), ref.circles.begin() + static_cast<std::ptrdiff_t>(n));
  for (std::size_t k = 0; k < n; ++k) {
    v.do_nothing.enclosed.push_back(enclosed_between(ref.circles[k], ref_previous(k), in.nodes));
    v.apparent_volume.push_back(increment_volume(ref_previous(k), ref.circles[k]));
  }

  // Floor: replica ensembles of the reference's size.
  const std::size_t size = in.reference_runs.size(), groups = size ? in.replica_runs.size() / size : 0;
  if (!in.replica_runs.empty() && groups * size != in.replica_runs.size()) {
    std::ostringstream w;
    w << in.replica_runs.size() - groups * size << " replica file(s) left out of the floor: the replicas are "
      << "grouped into ensembles of the reference's size (" << size << ")";
    v.warnings.push_back(w.str());
  }
  if (groups > 0) {
    FloorEstimate f;
    f.free_run.enclosed.assign(n, 0.0);
    f.one_step.enclosed.assign(n, 0.0);
    for (std::size_t gi = 0; gi < groups; ++gi) {
      std::vector<StockLineSet> members(
          in.replica_runs.begin() + static_cast<std::ptrdiff_t>(gi * size),
          in.replica_runs.begin() + static_cast<std::ptrdiff_t>((gi + 1) * size));
      std::vector<std::string> names;
      for (const auto& m : members) names.push_back(m.file.string());
      const StockLineSet rep = ensemble_mean(members);
      if (rep.circles.size() < n) {
        v.warnings.push_back("replica " + join(names, ", ") + " has only " +
                             std::to_string(rep.circles.size()) + " circles: left out of the floor");
        continue;
      }
      f.groups.push_back(join(names, ", "));
      accumulate_pair(f, ref, ref_initial_of(ref), rep, n, in.nodes);
    }
    if (!f.groups.empty()) {
      f.replicas = f.groups.size();
      scale_floor(f, 1.0 / static_cast<double>(f.replicas));
      v.floor = std::move(f);
    }
  }
  // Split floor: the reference's members against each other, half against half.
  if (in.split_floor) {
    if (size < 2) {
      v.warnings.push_back("split floor: the reference is one run; it needs an ensemble of at least two");
    } else {
      const std::size_t a = size / 2, splits = size % 2 == 0 ? a : size;
      FloorEstimate f;
      f.free_run.enclosed.assign(n, 0.0);
      f.one_step.enclosed.assign(n, 0.0);
      for (std::size_t s = 0; s < splits; ++s) {
        std::vector<StockLineSet> ha, hb;
        std::vector<std::string> na, nb;
        for (std::size_t i = 0; i < size; ++i) {
          const StockLineSet& run = in.reference_runs[(s + i) % size];
          (i < a ? ha : hb).push_back(run);
          (i < a ? na : nb).push_back(run.file.string());
        }
        const StockLineSet ma = ensemble_mean(ha), mb = ensemble_mean(hb);
        f.groups.push_back(join(na, ", ") + " | " + join(nb, ", "));
        accumulate_pair(f, ma, ref_initial_of(ma), mb, n, in.nodes);
      }
      f.replicas = splits;
      f.scale = split_floor_scale(size);
      scale_floor(f, f.scale / static_cast<double>(splits));
      v.split_floor = std::move(f);
    }
  }

  for (const auto& m : in.order) {
    ModelValidation mv;
    const StockLineSet& s = in.free_run.at(m);
    for (std::size_t k = 0; k < n; ++k) {
      mv.free_run.enclosed.push_back(enclosed_between(ref.circles[k], s.circles[k], in.nodes));
      mv.free_flags.push_back(s.circles[k].flags);
      mv.free_lines.push_back(s.circles[k]);
    }
    const auto os = in.one_step.find(m);
    if (os != in.one_step.end()) {
      Comparison c;
      for (std::size_t k = 0; k < n; ++k) {
        if (k >= os->second.circles.size()) {
          c.enclosed.push_back(kNaN);
          mv.one_step_flags.push_back(4);
          mv.one_step_failures.push_back("not run");
          mv.one_step_lines.push_back({});
          continue;
        }
        const CircleResult& cr = os->second.circles[k];
        CircleLine l{cr.line.r, cr.line.z, cr.mass_kg, 0};
        l.flags = (cr.negative_rise ? 1 : 0) | (cr.reaches_wall ? 2 : 0) | (cr.solved ? 0 : 4);
        c.enclosed.push_back(cr.solved ? enclosed_between(ref.circles[k], l, in.nodes) : kNaN);
        mv.one_step_flags.push_back(l.flags);
        mv.one_step_failures.push_back(cr.failure);
        if (!cr.solved)
          v.warnings.push_back(m + " one-step circle " + std::to_string(k + 1) + ": " + cr.failure);
        mv.one_step_lines.push_back(std::move(l));
      }
      mv.one_step = std::move(c);
    }
    v.per_model[m] = std::move(mv);
  }
  return v;
}

void write_validation(core::H5Writer& w, const Validation& v, const std::filesystem::path& model_file) {
  w.attr("/", "kind", std::string("validation"));
  w.attr("/", "model_file", model_file.string());
  w.attr("/", "dem_file", join(v.reference_files));
  w.attr("/", "n_circles", static_cast<std::int64_t>(v.circles));
  w.attr("/", "volume_source", v.volume_source);
  w.attr("/", "reference",
         std::string(v.reference_files.size() == 1 ? "one DEM run" : "ensemble mean of DEM runs"));
  w.attr("/", "floor", std::string(v.floor ? "measured" : "unknown: no replica DEM run given"));
  w.write_strings("/models", v.models, "models compared, in order");
  w.write_strings("/reference_files", v.reference_files, "DEM runs whose mean stock line is the reference");
  w.write("/charged_volume", v.charged_volume, "m^3", "V per circle: the volume charged in this circle");
  w.write("/cumulative_volume", v.cumulative_volume, "m^3",
          "V per circle: the volume charged up to and including this circle");
  w.write("/apparent_volume", v.apparent_volume, "m^3",
          "the reference's stock-line increment in this circle, revolved over the full ring");
  auto put = [&](const std::string& base, const Comparison& c, const std::string& what) {
    w.write(base + "/enclosed_volume", c.enclosed, "m^3", "V_n per circle (Eq. 17), " + what);
    w.write(base + "/er", c.er(v.charged_volume), "1", "Er = V_n / V, V charged in this circle, " + what);
    w.write(base + "/er_cumulative", c.er(v.cumulative_volume), "1",
            "Er = V_n / V, V charged up to and including this circle, " + what);
  };
  put("/do_nothing", v.do_nothing, "the reference's line k - 1 as the prediction of its line k");
  if (v.floor) {
    w.write_strings("/floor/replicas", v.floor->groups, "the DEM runs of each replica ensemble");
    put("/floor/free_run", v.floor->free_run, "reference against replica, mean over the replicas");
    put("/floor/one_step", v.floor->one_step,
        "reference against its line k - 1 plus a replica's increment of circle k, mean over the replicas");
  }
  if (v.split_floor) {
    w.write_strings("/split_floor/splits", v.split_floor->groups,
                    "the two halves of each split of the reference's members (half a | half b)");
    w.write_scalar("/split_floor/scale", v.split_floor->scale, "1",
                   "sqrt((2 / N) / (1 / a + 1 / b)): the halves' error scaled to two ensembles of N");
    put("/split_floor/free_run", v.split_floor->free_run,
        "estimated floor: half against half of the reference's members, mean over the splits, scaled");
    put("/split_floor/one_step", v.split_floor->one_step,
        "estimated one-step floor: a half's line k - 1 plus the other half's increment, against its line k, "
        "mean over the splits, scaled");
  }
  for (const auto& m : v.models) {
    const ModelValidation& mv = v.per_model.at(m);
    std::vector<double> er, vn;
    for (std::size_t k = 0; k < v.circles; ++k) er.push_back(mv.free_run.enclosed[k] / v.charged_volume[k]);
    w.write("/er/" + m, er, "1",
            "volume-ratio error Er = V_n / V per circle (Eq. 18), free run, V of this circle");
    w.write("/enclosed_volume/" + m, mv.free_run.enclosed, "m^3", "V_n per circle (Eq. 17), free run");
    put("/per_model/" + m + "/free_run", mv.free_run, "each circle on the model's own previous line");
    std::vector<std::int64_t> ff(mv.free_flags.begin(), mv.free_flags.end());
    w.write("/per_model/" + m + "/free_run/flags", ff, "1",
            "per circle: 1 negative rise, 2 reaches the wall");
    if (mv.one_step) {
      put("/per_model/" + m + "/one_step", *mv.one_step, "each circle grown on the reference's line k - 1");
      std::vector<std::int64_t> of(mv.one_step_flags.begin(), mv.one_step_flags.end());
      w.write("/per_model/" + m + "/one_step/flags", of, "1",
              "per circle: 1 negative rise, 2 reaches the wall, 4 not solved");
    }
  }
  for (std::size_t k = 0; k < v.circles; ++k) {
    const std::string b = "/circles/" + circle_name(k) + "/";
    const auto x = common_nodes(v.reference[k].r, v.reference[k].r, 0);
    w.write(b + "nodes", x, "m", "radial nodes of the reference line");
    w.write(b + "dem_z", interpolate(v.reference[k].r, v.reference[k].z, x), "m", "reference stock line");
    for (const auto& m : v.models) {
      const ModelValidation& mv = v.per_model.at(m);
      w.write(b + "model_z/" + m, interpolate(mv.free_lines[k].r, mv.free_lines[k].z, x), "m",
              "free-run model stock line on the nodes");
      if (mv.one_step && !mv.one_step_lines[k].r.empty())
        w.write(b + "one_step_z/" + m, interpolate(mv.one_step_lines[k].r, mv.one_step_lines[k].z, x), "m",
                "one-step model stock line on the nodes");
    }
  }
  if (!v.warnings.empty()) w.write_strings("/warnings", v.warnings, "warnings raised while comparing");
}

}  // namespace stockline::growth
