// Seeded, portable random numbers: std::mt19937_64 (its output sequence is fixed by
// the C++ standard) and our own transforms, because std::uniform_real_distribution
// and std::normal_distribution differ between standard libraries. The same seed
// gives the same numbers with libstdc++ and libc++ (up to libm's log/cos/sin).
#pragma once

#include <cstdint>
#include <random>

namespace rampart::model {

/// Derives independent stream seeds from one user seed (SplitMix64 finaliser).
inline std::uint64_t DeriveSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// Uniform and standard normal draws from std::mt19937_64.
class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  /// Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  /// Standard normal by the Box-Muller transform (pairs; the second value is cached).
  double Normal();

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace rampart::model
