#include "stockline/core/progress.hpp"

#include <atomic>
#include <cstdio>

namespace stockline::core {

namespace {
std::atomic<bool> g_enabled{true};
}

void Progress::set_enabled(bool on) { g_enabled = on; }
bool Progress::enabled() { return g_enabled; }

Progress::Progress(std::string label, double total, std::string unit, double interval_s)
    : label_(std::move(label)), total_(total), unit_(std::move(unit)), interval_s_(interval_s) {
  start_ = last_ = std::chrono::steady_clock::now();
}

namespace {
// Whether a line is due (forced, or interval_s since the last one); if so, moves `last` to now and gives
// the time since `start`.
bool due(std::chrono::steady_clock::time_point& last, std::chrono::steady_clock::time_point start,
         double interval_s, bool force, double& elapsed) {
  const auto now = std::chrono::steady_clock::now();
  if (!force && std::chrono::duration<double>(now - last).count() < interval_s) return false;
  last = now;
  elapsed = std::chrono::duration<double>(now - start).count();
  return true;
}

// One progress line: `frac` of the work done (by count, or by cost when `of` says so), the ETA from it once
// it exceeds min_frac.
void print_line(const std::string& label, double frac, const char* of, double done, double total,
                const std::string& unit, double elapsed, double min_frac, const std::string& detail) {
  std::fprintf(stderr, "[%s] %.1f%%%s (%.4g/%.4g %s) %.0f s elapsed", label.c_str(), 100.0 * frac, of, done,
               total, unit.c_str(), elapsed);
  if (frac > min_frac && frac < 1.0) std::fprintf(stderr, ", ~%.0f s left", elapsed * (1.0 - frac) / frac);
  if (!detail.empty()) std::fprintf(stderr, "  %s", detail.c_str());
  std::fprintf(stderr, "\n");
}
}  // namespace

void Progress::update(double done, const std::string& detail, bool force) {
  double elapsed = 0.0;
  if (!g_enabled || !due(last_, start_, interval_s_, force, elapsed)) return;
  print_line(label_, total_ > 0 ? done / total_ : 0.0, "", done, total_, unit_, elapsed, 1e-3, detail);
  printed_ = true;
}

void Progress::update_by_cost(double done, double cost_done, double cost_total, const std::string& detail,
                              bool force) {
  double elapsed = 0.0;
  if (!g_enabled || !due(last_, start_, interval_s_, force, elapsed)) return;
  print_line(label_, cost_total > 0 ? cost_done / cost_total : 0.0, " of the cost", done, total_, unit_,
             elapsed, 1e-6, detail);
  printed_ = true;
}

void Progress::finish(const std::string& detail) {
  if (!g_enabled) return;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::fprintf(stderr, "[%s] done in %.2f s%s%s\n", label_.c_str(), elapsed, detail.empty() ? "" : "  ",
               detail.c_str());
}

}  // namespace stockline::core
