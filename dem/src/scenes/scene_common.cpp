#include "stockline/dem/scenes/scene_common.hpp"

#include <cstdint>
#include <limits>

namespace stockline::dem::scenes {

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
  return "unknown";
}

RunControl parse_run_control(core::Section& s) {
  using core::Range;
  RunControl r;
  r.dt_fraction = s.number_or("dt_fraction", r.dt_fraction, Range::open_closed(0.0, 1.0),
                              "time step as a fraction of min(Rayleigh time, Hertz collision time at v_max)");
  r.dt_s = s.number_or("dt_s", 0.0, Range::non_negative(), "explicit time step in s (0: automatic)");
  r.force_dt = s.boolean_or("force_dt", false, "accept a dt_s above the stable bound (on purpose only)");
  r.v_max_m_per_s = s.number_or("v_max_m_per_s", r.v_max_m_per_s, Range::positive(),
                                "largest impact speed, for the Hertz collision time (m/s)");
  r.settle_ke_per_mass = s.number_or("settle_ke_J_per_kg", r.settle_ke_per_mass, Range::positive(),
                                     "settled when kinetic energy per unit mass falls below this (J/kg)");
  r.settle_check_s = s.number_or("settle_check_s", r.settle_check_s, Range::positive(),
                                 "simulated time between settling checks (s)");
  r.min_settle_s = s.number_or("min_settle_s", r.min_settle_s, Range::non_negative(),
                               "settle at least this long after an insertion ends (s)");
  r.max_time_s = s.number_or("max_time_s", r.max_time_s, Range::positive(),
                             "simulated-time limit; beyond it the run ends with status timeout (s)");
  r.max_wall_s = s.number_or("max_wall_s", 0.0, Range::non_negative(), "wall-clock limit (s, 0: none)");
  r.snapshots = static_cast<int>(
      s.integer_or("snapshots", 0, 0, 1000,
                   "particle snapshots (XDMF + HDF5 for ParaView) at the end of each stage (each circle of a "
                   "charging run); 0: none"));
  r.snapshot_every_steps =
      s.integer_or("snapshot_every_steps", 0, 0, std::numeric_limits<std::int32_t>::max(),
                   "time series: also a snapshot every N time steps, in the same .xdmf "
                   "collection (0: none)");
  r.snapshot_every_s = s.number_or("snapshot_every_s", 0.0, Range::non_negative(),
                                   "time series: also a snapshot at the first step at or after every T s of "
                                   "simulated time, in the same .xdmf collection (0: none)");
  s.finish();
  return r;
}

}  // namespace stockline::dem::scenes
