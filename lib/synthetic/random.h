// Counter-based hashing and random numbers for the renderer: every random
// value is a pure function of its key (seed, frame, pixel, lattice cell), so
// images do not depend on the thread schedule or on evaluation order.
#pragma once

#include <cmath>
#include <cstdint>

namespace anchorloc {

// SplitMix64 finaliser (Steele et al., "Fast splittable pseudorandom number
// generators", OOPSLA 2014): a bijective 64-bit mix.
inline uint64_t MixBits(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Hash of a key and one more value; chain it to hash several values.
inline uint64_t HashCombine(uint64_t key, uint64_t value) { return MixBits(key ^ MixBits(value)); }

// Hash of a seed and a 2D integer lattice cell.
inline uint64_t HashCell(uint64_t seed, int64_t i, int64_t j) {
  return HashCombine(HashCombine(seed, static_cast<uint64_t>(i)), static_cast<uint64_t>(j));
}

// Maps a hash to a double uniform in [0, 1) using its top 53 bits.
inline double HashToUnit(uint64_t hash) { return static_cast<double>(hash >> 11) * 0x1.0p-53; }

// A small stream generator keyed by a hash (e.g. of seed, frame and pixel).
class KeyedRandom {
 public:
  explicit KeyedRandom(uint64_t key) : state_(MixBits(key)) {}

  uint64_t NextBits() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return MixBits(state_);
  }

  // Uniform in [0, 1).
  double Uniform() { return HashToUnit(NextBits()); }

  // Standard normal sample (Box-Muller; one of the pair is discarded to keep
  // the stream stateless between calls).
  double Gaussian() {
    const double u1 = 1.0 - Uniform();  // (0, 1]: log is finite
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

 private:
  uint64_t state_;
};

}  // namespace anchorloc
