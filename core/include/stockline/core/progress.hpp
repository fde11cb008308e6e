#pragma once
// Progress lines on stderr for long runs: at most one line per `interval_s`, with rate and ETA.
#include <chrono>
#include <cstdint>
#include <string>

namespace stockline::core {

class Progress {
 public:
  Progress(std::string label, double total, std::string unit, double interval_s = 2.0);
  // Report `done` units of `total`; prints when the interval has passed (or force).
  void update(double done, const std::string& detail = "", bool force = false);
  // Report `done` units of `total` where the units cost unequal amounts: the percentage and the ETA come
  // from `cost_done` of `cost_total` (e.g. particles x steps), not from a straight line in units.
  void update_by_cost(double done, double cost_done, double cost_total, const std::string& detail = "",
                      bool force = false);
  void finish(const std::string& detail = "");
  static void set_enabled(bool on);  // global switch (--quiet)
  static bool enabled();

 private:
  std::string label_;
  double total_;
  std::string unit_;
  double interval_s_;
  std::chrono::steady_clock::time_point start_, last_;
  bool printed_ = false;
};

}  // namespace stockline::core
