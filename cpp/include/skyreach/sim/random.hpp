// Reproducible Gaussian noise for the simulator.
//
// std::normal_distribution is implementation-defined (libstdc++, libc++ and MSVC give different
// sequences for the same engine), so the simulator draws from std::mt19937_64, whose output the
// standard fixes bit for bit, and turns it into normals with its own Box-Muller transform. Results
// then agree across standard libraries up to the last-ulp differences of log/sin/cos.
//
// Independent streams (base motion, ambient, sensor noise, ...) are seeded from one user seed by
// splitmix64, so changing e.g. a noise level does not change the base-motion realisation.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace skyreach::sim {

// splitmix64 finaliser (Steele, Lea, Flood 2014): decorrelates nearby seeds.
inline std::uint64_t mix_seed(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Seed of stream `stream` derived from the user seed.
inline std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t stream) {
  return mix_seed(mix_seed(seed) ^ mix_seed(stream + 0x5851F42D4C957F2Dull));
}

// Stream identifiers used by the simulator (documented so that results can be reproduced piecewise).
namespace streams {
inline constexpr std::uint64_t excitation = 1;      // band-limited random base motion
inline constexpr std::uint64_t ambient = 2;         // + DOF index: broadband ambient, one per DOF
inline constexpr std::uint64_t gap_noise = 1000;    // + DOF index
inline constexpr std::uint64_t geophone_noise = 2000;  // + DOF index
inline constexpr std::uint64_t base_sensor_noise = 3000;  // + DOF index
}  // namespace streams

// Standard normal variates from mt19937_64 by Marsaglia's polar form of the Box-Muller transform
// (both outputs used; no trigonometric call, which halves the cost of the simulator's sensor noise).
class NormalSource {
 public:
  explicit NormalSource(std::uint64_t seed = 1) : engine_(seed) {}

  void seed(std::uint64_t s) {
    engine_.seed(s);
    has_spare_ = false;
  }

  // Uniform on (0, 1]: the top 53 bits, offset by one so that log() never sees 0.
  double uniform() { return static_cast<double>((engine_() >> 11) + 1) * 0x1.0p-53; }

  // Uniform on [-1, 1), 54 bits.
  double symmetric_uniform() {
    return static_cast<double>(static_cast<std::int64_t>(engine_() >> 10) - (std::int64_t(1) << 53)) * 0x1.0p-53;
  }

  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    // A point uniform in the unit disc (rejection, accepted with probability pi/4): its angle and
    // squared radius are independent, so (x, y) sqrt(-2 ln q / q) are two independent normals.
    double x, y, q;
    do {
      x = symmetric_uniform();
      y = symmetric_uniform();
      q = x * x + y * y;
    } while (q >= 1.0 || q == 0.0);
    const double f = std::sqrt(-2.0 * std::log(q) / q);
    spare_ = y * f;
    has_spare_ = true;
    return x * f;
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace skyreach::sim
