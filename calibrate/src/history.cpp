#include "stockline/calibrate/history.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "stockline/core/errors.hpp"

namespace stockline::calibrate {

bool Evaluation::ok() const {
  if (status.empty()) return false;
  for (auto s : status)
    if (s != 0) return false;
  return true;
}

double Evaluation::mean_deg() const {
  if (!ok()) return std::numeric_limits<double>::quiet_NaN();
  double m = 0.0;
  for (double a : angle_deg) m += a;
  return m / static_cast<double>(angle_deg.size());
}

double Evaluation::sd_deg() const {
  if (!ok()) return std::numeric_limits<double>::quiet_NaN();
  if (angle_deg.size() < 2) return 0.0;
  const double m = mean_deg();
  double v = 0.0;
  for (double a : angle_deg) v += (a - m) * (a - m);
  return std::sqrt(v / static_cast<double>(angle_deg.size() - 1));
}

double Evaluation::stderr_deg() const {
  if (!ok()) return std::numeric_limits<double>::quiet_NaN();
  return sd_deg() / std::sqrt(static_cast<double>(angle_deg.size()));
}

const Evaluation* History::find(const std::vector<double>& values,
                                const std::vector<std::uint64_t>& seeds) const {
  for (const auto& e : evals_)
    if (e.values == values && e.seeds == seeds)
      return &e;  // exact: a replayed NLopt point has identical bits
  return nullptr;
}

void History::save(const std::filesystem::path& path, const core::Provenance& prov,
                   const std::function<void(core::H5Writer&)>& extra) const {
  core::H5Writer w(path);
  w.provenance(prov);
  w.attr("/", "kind", std::string("calibration"));
  w.attr("/", "objective", header_.objective);
  w.attr("/header", "signature_source", header_.signature_source);
  std::vector<std::string> keys, vals;
  for (const auto& [k, v] : header_.signature) keys.push_back(k), vals.push_back(v);
  if (keys.empty()) keys.push_back(""), vals.push_back("");
  w.write_strings("/header/signature_keys", keys, "resolved keys identifying the objective set-up");
  w.write_strings("/header/signature_values", vals, "their values");
  w.write_strings("/parameters/names", header_.parameter_names,
                  "objective parameters (columns of /evaluations/values)");
  w.write_strings("/parameters/units", header_.parameter_units, "their units");

  const std::size_t n = evals_.size(), p = header_.parameter_names.size();
  w.attr("/evaluations", "count", static_cast<std::int64_t>(n));
  if (n == 0) {
    if (extra) extra(w);
    w.commit();
    return;
  }
  std::vector<std::string> phase, messages;
  std::vector<double> values, angle, time, mean, se, wall, cpu;
  std::vector<std::int64_t> offset{0}, seeds, status, ok;
  for (const auto& e : evals_) {
    phase.push_back(e.phase);
    values.insert(values.end(), e.values.begin(), e.values.end());
    for (std::size_t r = 0; r < e.seeds.size(); ++r) {
      seeds.push_back(static_cast<std::int64_t>(e.seeds[r]));
      angle.push_back(e.angle_deg[r]);
      time.push_back(e.time_s[r]);
      status.push_back(e.status[r]);
      messages.push_back(e.messages[r]);
    }
    offset.push_back(static_cast<std::int64_t>(seeds.size()));
    mean.push_back(e.mean_deg());
    se.push_back(e.stderr_deg());
    wall.push_back(e.wall_s);
    cpu.push_back(e.cpu_s);
    ok.push_back(e.ok() ? 1 : 0);
  }
  w.write_strings("/evaluations/phase", phase, "scan, candidate-scan, optimise or recheck");
  w.write("/evaluations/values", values, "see /parameters/units", "parameter vector of each evaluation",
          {n, p});
  w.write("/evaluations/replicate_offset", offset, "1",
          "replicates of evaluation i are entries [offset[i], offset[i+1]) of the per-replicate datasets");
  w.write("/evaluations/seeds", seeds, "1", "per replicate: random seed");
  w.write("/evaluations/angle_deg", angle, "deg", "per replicate: angle of repose (NaN when failed)");
  w.write("/evaluations/time_s", time, "s", "per replicate: wall time");
  w.write("/evaluations/status", status, "1", "per replicate: 0 ok, 1 failed");
  w.write_strings("/evaluations/messages", messages, "per replicate: failure message (empty when ok)");
  w.write("/evaluations/mean_angle_deg", mean, "deg", "mean angle over the replicates (NaN when any failed)");
  w.write("/evaluations/stderr_deg", se, "deg", "standard error of the mean angle");
  w.write("/evaluations/wall_s", wall, "s", "wall time of the evaluation");
  w.write("/evaluations/cpu_s", cpu, "s", "CPU time of the evaluation, all threads (NaN: not recorded)");
  w.write("/evaluations/ok", ok, "1", "1 when every replicate succeeded");
  if (extra) extra(w);
  w.commit();
}

History History::load(const std::filesystem::path& path) {
  core::H5Reader r(path);
  if (!r.has_attr("/", "kind") || r.attr_string("/", "kind") != "calibration")
    throw core::InputError(path.string() +
                           ": not a calibration history (root attribute kind != \"calibration\")");
  Header h;
  h.objective = r.attr_string("/", "objective");
  h.signature_source =
      r.has_attr("/header", "signature_source") ? r.attr_string("/header", "signature_source") : "";
  const auto keys = r.strings("/header/signature_keys");
  const auto vals = r.strings("/header/signature_values");
  for (std::size_t i = 0; i < keys.size() && i < vals.size(); ++i)
    if (!keys[i].empty()) h.signature.emplace_back(keys[i], vals[i]);
  h.parameter_names = r.strings("/parameters/names");
  h.parameter_units = r.strings("/parameters/units");
  History out(h);
  if (!r.exists("/evaluations/phase")) return out;
  const auto phase = r.strings("/evaluations/phase");
  const auto values = r.doubles("/evaluations/values");
  const auto offset = r.integers("/evaluations/replicate_offset");
  const auto seeds = r.integers("/evaluations/seeds");
  const auto angle = r.doubles("/evaluations/angle_deg");
  const auto time = r.doubles("/evaluations/time_s");
  const auto status = r.integers("/evaluations/status");
  const auto messages = r.strings("/evaluations/messages");
  const auto wall = r.doubles("/evaluations/wall_s");
  // Histories written before CPU time was recorded lack /evaluations/cpu_s.
  const auto cpu = r.exists("/evaluations/cpu_s") ? r.doubles("/evaluations/cpu_s") : std::vector<double>{};
  const std::size_t n = phase.size(), p = h.parameter_names.size();
  if (values.size() != n * p || offset.size() != n + 1 || wall.size() != n)
    throw core::InputError(path.string() + ": inconsistent calibration history (dataset sizes disagree)");
  const std::size_t reps = seeds.size();
  if (angle.size() != reps || time.size() != reps || status.size() != reps || messages.size() != reps)
    throw core::InputError(path.string() +
                           ": inconsistent calibration history (per-replicate datasets differ in length)");
  for (std::size_t i = 0; i < n; ++i)
    if (offset[i] < 0 || offset[i] > offset[i + 1] || static_cast<std::size_t>(offset[i + 1]) > reps)
      throw core::InputError(path.string() + ": /evaluations/replicate_offset[" + std::to_string(i + 1) +
                             "] = " + std::to_string(offset[i + 1]) + " is out of order or beyond the " +
                             std::to_string(reps) + " replicates");
  for (std::size_t i = 0; i < n; ++i) {
    Evaluation e;
    e.phase = phase[i];
    e.values.assign(values.begin() + static_cast<std::ptrdiff_t>(i * p),
                    values.begin() + static_cast<std::ptrdiff_t>((i + 1) * p));
    for (auto k = offset[i]; k < offset[i + 1]; ++k) {
      const auto u = static_cast<std::size_t>(k);
      e.seeds.push_back(static_cast<std::uint64_t>(seeds.at(u)));
      e.angle_deg.push_back(angle.at(u));
      e.time_s.push_back(time.at(u));
      e.status.push_back(status.at(u));
      e.messages.push_back(messages.at(u));
    }
    e.wall_s = wall[i];
    e.cpu_s = i < cpu.size() ? cpu[i] : std::numeric_limits<double>::quiet_NaN();
    out.append(std::move(e));
  }
  return out;
}

}  // namespace stockline::calibrate
