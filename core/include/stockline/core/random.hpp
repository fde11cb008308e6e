#pragma once
// Random streams, one policy for the whole tree:
//  - A stream is a pure function of (seed, key): stream_seed(seed, key) seeds it, so the same config and
//    seed draw the same numbers whatever the thread count, the order in which streams are made or how many
//    other streams exist (a source, a replicate, a noise point each has its own key).
//  - The numbers are the same on every platform: the engines are SplitMix64 below or std::mt19937_64 (both
//    exactly specified), and the distributions are ours (uniform from the top 53 bits, normal by
//    Box-Muller), not <random>'s distributions, whose algorithms differ between standard libraries. The
//    one exception is the analytic stand-in objective of calibrate/ (a test tool), whose normal deviates
//    come from std::normal_distribution on a keyed std::mt19937_64: the same on one standard library.
// splitmix64 is the output function of Steele, Lea and Flood's SplitMix64 (OOPSLA 2014): a bijective mix
// of 64 bits whose outputs pass BigCrush even for consecutive inputs.
#include <cstdint>

namespace stockline::core {

// One mixing step.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// The seed of stream `key` of a run seeded with `seed`.
constexpr std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t key) {
  return splitmix64(seed ^ splitmix64(key + 1));
}

// [0, 1) from the top 53 bits of a 64-bit draw.
constexpr double uniform_from_bits(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }

// The SplitMix64 generator with a uniform and a normal distribution.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next_u64();
  double uniform();  // (0, 1): never 0, so log(uniform()) is finite
  double normal();   // standard normal, Box-Muller (pairs: every second call returns the spare)

 private:
  std::uint64_t state_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace stockline::core
