#pragma once
// Seeded randomness whose output is the same on every standard library: std::mt19937_64's
// sequence is fixed by the standard, but its distributions (uniform_real_distribution …) are
// not, so doubles and integers are derived from the raw 64-bit words here.
#include <cstdint>
#include <random>

namespace amrvr::gen {

class Rng {
public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n) by rejection, so no value is favoured.
  std::uint64_t below(std::uint64_t n) {
    const std::uint64_t limit = UINT64_MAX - UINT64_MAX % n;
    for (;;) {
      const std::uint64_t v = engine_();
      if (v < limit) return v % n;
    }
  }
  std::uint64_t next() { return engine_(); }

private:
  std::mt19937_64 engine_;
};

// SplitMix64 finaliser: a stateless hash of lattice coordinates for value noise.
inline std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

} // namespace amrvr::gen
