// A seeded random source whose sequence is fixed by this file alone (not by the standard
// library's distributions), so that `sg3d synth --seed N` gives the same building everywhere.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace sg3d {

class Random {
 public:
  explicit Random(uint64_t seed) : engine_(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}

  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  int Int(int lo, int hi) {  // inclusive
    return lo + static_cast<int>(Uniform() * (hi - lo + 1));
  }
  bool Chance(double p) { return Uniform() < p; }
  double Normal(double sigma) {  // Box–Muller
    const double u1 = 1.0 - Uniform(), u2 = Uniform();
    return sigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
  uint64_t Next() { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

}  // namespace sg3d
