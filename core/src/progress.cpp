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

void Progress::update(double done, const std::string& detail, bool force) {
  if (!g_enabled) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  if (!force && since < interval_s_) return;
  last_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double frac = total_ > 0 ? done / total_ : 0.0;
  std::fprintf(stderr, "[%s] %.1f%% (%.4g/%.4g %s) %.0f s elapsed", label_.c_str(), 100.0 * frac, done,
               total_, unit_.c_str(), elapsed);
  if (frac > 1e-3 && frac < 1.0) std::fprintf(stderr, ", ~%.0f s left", elapsed * (1.0 - frac) / frac);
  if (!detail.empty()) std::fprintf(stderr, "  %s", detail.c_str());
  std::fprintf(stderr, "\n");
  printed_ = true;
}

void Progress::update_by_cost(double done, double cost_done, double cost_total, const std::string& detail,
                              bool force) {
  if (!g_enabled) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  if (!force && since < interval_s_) return;
  last_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double frac = cost_total > 0 ? cost_done / cost_total : 0.0;
  std::fprintf(stderr, "[%s] %.1f%% of the cost (%.4g/%.4g %s) %.0f s elapsed", label_.c_str(), 100.0 * frac,
               done, total_, unit_.c_str(), elapsed);
  if (frac > 1e-6 && frac < 1.0) std::fprintf(stderr, ", ~%.0f s left", elapsed * (1.0 - frac) / frac);
  if (!detail.empty()) std::fprintf(stderr, "  %s", detail.c_str());
  std::fprintf(stderr, "\n");
  printed_ = true;
}

void Progress::finish(const std::string& detail) {
  if (!g_enabled) return;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::fprintf(stderr, "[%s] done in %.2f s%s%s\n", label_.c_str(), elapsed, detail.empty() ? "" : "  ",
               detail.c_str());
}

}  // namespace stockline::core
