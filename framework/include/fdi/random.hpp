#pragma once

// Seeded random streams for simulated plants: the same seed gives the same numbers on every
// platform (no std:: distributions, whose algorithms differ between standard libraries).

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>

namespace fdi {

/// SplitMix64 (Steele, Lea and Flood 2014): turns one seed into well-mixed seeds.
inline std::uint64_t SplitMix(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// The seed of one run: the run's seed mixed with the scenario's. The noise streams, the
/// staircases and the scenario's fault draws each derive their own generator from it.
inline std::uint64_t RunSeed(std::uint64_t scenario_seed, std::uint64_t run_seed) {
  std::uint64_t mix = scenario_seed * 0x9e3779b97f4a7c15ULL ^ run_seed;
  return SplitMix(mix);
}

/// A generator of its own for one purpose of a run: the run seed mixed with a constant that
/// names the purpose, so that drawing more for one purpose moves no other's numbers.
inline std::mt19937_64 StreamOf(std::uint64_t run_seed, std::uint64_t purpose) {
  std::uint64_t seed = run_seed ^ purpose;
  return std::mt19937_64(SplitMix(seed));
}

/// Uniform in [lo, hi) from the top 53 bits of one draw. mt19937_64's bits are the same
/// everywhere; std::uniform_real_distribution's are not.
inline double UniformIn(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
}

/// Standard normal numbers: xoshiro256** (Blackman and Vigna 2018) bits and the ziggurat method
/// with 128 blocks (Marsaglia and Tsang 2000, in the form of Doornik 2005): one 64-bit draw per
/// number in 98 % of cases, a wedge test with two exponentials or the tail otherwise.
class NormalStream {
 public:
  void Seed(std::uint64_t seed) {
    for (auto& word : s_) word = SplitMix(seed);
  }

  double operator()() {
    // The common case inline, the rest out of line.
    const std::uint64_t bits = Next();
    const double u = static_cast<double>(bits >> 11) * 0x1.0p-52 - 1.0;  // [-1, 1)
    const unsigned i = static_cast<unsigned>(bits & 0x7F);
    if (std::abs(u) < kTables.ratio[i]) [[likely]] {
      return u * kTables.x[i];  // inside a rectangle
    }
    return Edge(u, i);
  }

  /// Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

 private:
  static constexpr int kBlocks = 128;
  static constexpr double kR = 3.442619855899;       // where the tail starts
  static constexpr double kV = 9.91256303526217e-3;  // the area of each block
  struct Tables {
    double x[kBlocks + 1];
    double ratio[kBlocks];
    Tables() {
      double f = std::exp(-0.5 * kR * kR);
      x[0] = kV / f;  // the bottom block, with the tail folded in
      x[1] = kR;
      x[kBlocks] = 0.0;
      for (int i = 2; i < kBlocks; ++i) {
        x[i] = std::sqrt(-2.0 * std::log(kV / x[i - 1] + f));
        f = std::exp(-0.5 * x[i] * x[i]);
      }
      for (int i = 0; i < kBlocks; ++i) ratio[i] = x[i + 1] / x[i];
    }
  };
  // Built when the library loads, so a draw reads them without a guard.
  static inline const Tables kTables{};

  // A draw (u, i) outside block i's rectangle: the tail, the wedge, or a new draw.
  [[gnu::noinline]] double Edge(double u, unsigned i) {
    const Tables& z = kTables;
    for (;;) {
      if (i == 0) return Tail(u < 0.0);
      const double x = u * z.x[i];
      const double f0 = std::exp(-0.5 * (z.x[i] * z.x[i] - x * x));
      const double f1 = std::exp(-0.5 * (z.x[i + 1] * z.x[i + 1] - x * x));
      if (f1 + Uniform() * (f0 - f1) < 1.0) return x;  // under the density in the wedge
      const std::uint64_t bits = Next();
      u = static_cast<double>(bits >> 11) * 0x1.0p-52 - 1.0;
      i = static_cast<unsigned>(bits & 0x7F);
      if (std::abs(u) < z.ratio[i]) return u * z.x[i];
    }
  }

  double Tail(bool negative) {
    double x, y;
    do {
      x = std::log(1.0 - Uniform()) / kR;  // log of (0, 1]
      y = std::log(1.0 - Uniform());
    } while (-2.0 * y < x * x);
    return negative ? x - kR : kR - x;
  }

  std::uint64_t Next() {
    const std::uint64_t result = std::rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = std::rotl(s_[3], 45);
    return result;
  }

  std::uint64_t s_[4] = {1, 2, 3, 4};
};

}  // namespace fdi
