// Portable random numbers: xoshiro256** seeded by splitmix64, and our own distributions, so
// that the same seed gives the same numbers with every standard library (std:: distributions
// are implementation-defined).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace sandpile {

inline std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 1) { reseed(seed); }
  void reseed(std::uint64_t seed) {
    for (auto& w : s_) w = splitmix64(seed);
  }
  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Standard normal by Box-Muller (for tests and synthetic series; the engine's physics uses
  // only uniform(), whose bits are the same everywhere, while log and cos may differ in the
  // last bit between C libraries).
  double normal() {
    const double r = std::sqrt(-2.0 * std::log(1.0 - uniform()));  // 1 - u in (0, 1]
    return r * std::cos(6.283185307179586 * uniform());
  }
  const std::array<std::uint64_t, 4>& state() const { return s_; }
  void setState(const std::array<std::uint64_t, 4>& s) { s_ = s; }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> s_{};
};

// Independent streams derived from one job seed, one per purpose, so that e.g. the initial
// pile does not depend on the feeding parameters.
// FeedPauses: the stop times of scene.feed.pauses (the mode-memory experiment), so that the
// drops' radii and positions are those of the same job without pauses.
enum class RngStream : std::uint64_t {
  Pile = 0x70696c65ULL,
  Feed = 0x66656564ULL,
  FeedPauses = 0x70617573ULL,
};
inline Rng makeRng(std::uint64_t seed, RngStream stream) {
  std::uint64_t s = seed ^ (static_cast<std::uint64_t>(stream) * 0xd1b54a32d192ed03ULL);
  return Rng(splitmix64(s));
}

}  // namespace sandpile
