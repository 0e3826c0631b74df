#pragma once
// Deterministic random numbers: the same seed gives the same values on every machine and for
// every thread count (counter-based: value i depends on (seed, i) alone).

#include <cmath>
#include <cstdint>

namespace endocast::detail {

constexpr std::uint64_t splitmix64(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// Uniform double in [0, 1) from 53 random bits.
constexpr double unit_double(std::uint64_t bits) noexcept {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

/// Standard normal deviate number `index` of stream `seed` (Box-Muller on two hashed uniforms).
inline double normal_deviate(std::uint64_t seed, std::uint64_t index) noexcept {
  const std::uint64_t a = splitmix64(seed ^ splitmix64(2 * index));
  const std::uint64_t b = splitmix64(seed ^ splitmix64(2 * index + 1));
  const double u1 = 1.0 - unit_double(a);  // (0, 1]
  const double u2 = unit_double(b);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

/// Sequential generator for building scenes (polyp sizes, positions, ...).
class Random {
public:
  explicit Random(std::uint64_t seed) noexcept : state_(splitmix64(seed)) {}
  std::uint64_t next() noexcept { return splitmix64(state_++); }
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * unit_double(next()); }
  int integer(int lo, int hi) noexcept {  // inclusive
    return lo + static_cast<int>(next() % static_cast<std::uint64_t>(hi - lo + 1));
  }

private:
  std::uint64_t state_;
};

}  // namespace endocast::detail
