#include "stockline/core/random.hpp"

#include <cmath>
#include <numbers>
#include <utility>

namespace stockline::core {

std::uint64_t SplitMix64::next_u64() {
  // splitmix64 adds the increment before it mixes, so the output is the mix of the advanced state.
  return splitmix64(std::exchange(state_, state_ + 0x9E3779B97F4A7C15ull));
}

double SplitMix64::uniform() { return (static_cast<double>(next_u64() >> 11) + 0.5) * 0x1.0p-53; }

double SplitMix64::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double u1 = uniform(), u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2.0 * std::numbers::pi * u2);
  has_spare_ = true;
  return r * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace stockline::core
