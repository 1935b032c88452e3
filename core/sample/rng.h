// A small portable random generator for the sample library (internal).
//
// std::normal_distribution and friends differ between standard libraries;
// the sample data must be the same everywhere for a given seed, so the
// library draws from splitmix64 and converts to doubles itself.
//
// Thread-safety: a value type; one instance per thread.
#pragma once

#include <cmath>
#include <cstdint>

namespace toonstyle::sample::internal {

class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  // Seeds from several values, so (seed, character, class, clip) streams
  // are independent of each other.
  Rng(uint64_t a, uint64_t b, uint64_t c = 0, uint64_t d = 0)
      : state_(a * 0x9E3779B97F4A7C15ull ^ Mix(b + 1) ^ Mix(Mix(c + 2)) ^
               Mix(Mix(Mix(d + 3)))) {}

  uint64_t Next() {
    state_ += 0x9E3779B97F4A7C15ull;
    return Mix(state_);
  }
  // Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

 private:
  static uint64_t Mix(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  uint64_t state_;
};

}  // namespace toonstyle::sample::internal
