// A seeded 64-bit linear congruential generator: Knuth's MMIX constants (The Art of Computer
// Programming, vol. 2, §3.3.4). The same sequence on every standard library and one multiply per
// draw; its low bits are weak, so callers take high bits (`Next() >> 11`).
#pragma once

#include <cstdint>

namespace vdtm {

class Lcg64 {
 public:
  explicit Lcg64(uint64_t state) : state_(state) {}
  // Advances the state and returns it.
  uint64_t Next() {
    state_ = state_ * 6364136223846793005ull + 1442695040888963407ull;
    return state_;
  }

 private:
  uint64_t state_;
};

}  // namespace vdtm
