// Seeded randomness for the synthetic capture. Every random value is a pure function of
// (seed, stream, index...), never of call order or thread scheduling, so a parallel render with the
// same seed gives identical bytes. std:: distributions are avoided because their output differs
// between standard libraries.
#pragma once

#include <cmath>
#include <cstdint>

#include "core/numbers.h"

namespace vdtm {

// SplitMix64's finaliser (Steele, Lea, Flood 2014, "Fast splittable pseudorandom number
// generators"): a bijective 64-bit mix with full avalanche.
constexpr uint64_t SynthMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

constexpr uint64_t SynthHashCombine(uint64_t a, uint64_t b) {
  return SynthMix64(a ^ (SynthMix64(b) + 0x632BE59BD9B4E019ull));
}

constexpr uint64_t SynthHash(uint64_t a, uint64_t b) { return SynthHashCombine(a, b); }
constexpr uint64_t SynthHash(uint64_t a, uint64_t b, uint64_t c) {
  return SynthHashCombine(SynthHashCombine(a, b), c);
}
constexpr uint64_t SynthHash(uint64_t a, uint64_t b, uint64_t c, uint64_t d) {
  return SynthHashCombine(SynthHash(a, b, c), d);
}

// Uniform in [0, 1) from the top 53 bits.
inline double SynthUnit(uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }
inline float SynthUnitF(uint64_t h) { return static_cast<float>(h >> 40) * 0x1.0p-24f; }

// A small sequential generator for set-up work (camera noise, exposures), seeded per purpose.
class SynthRng {
 public:
  explicit SynthRng(uint64_t seed) : state_(SynthMix64(seed)) {}
  uint64_t Next() { return SynthMix64(state_++); }
  double Uniform() { return SynthUnit(Next()); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Box-Muller, keeping one of the pair so that every draw consumes exactly two numbers.
  double Normal() {
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }

 private:
  uint64_t state_;
};

}  // namespace vdtm
