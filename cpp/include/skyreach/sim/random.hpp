// Reproducible Gaussian noise for the simulator.
//
// std::normal_distribution is implementation-defined (libstdc++, libc++ and MSVC give different
// sequences for the same engine), so the simulator has its own: the xoshiro256** generator
// (Blackman & Vigna, 2018; 256 bits of state, period 2^256 - 1, seeded through splitmix64), whose
// output is fixed by its definition, and the ziggurat method for normals (Marsaglia & Tsang, 2000,
// with Doornik's 2005 layout of 128 layers). A normal then costs one 64-bit draw and a table look-up
// on 98.8 % of the calls: the simulator draws several per control sample, which with the polar
// Box-Muller method (a log and a square root per pair) used to be a tenth of its time. Results agree
// across standard libraries up to the last-ulp differences of exp/log on the rare wedge and tail
// draws.
//
// Independent streams (base motion, ambient, sensor noise, ...) are seeded from one user seed by
// splitmix64, so changing e.g. a noise level does not change the base-motion realisation.
#pragma once

#include <cmath>
#include <cstdint>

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
inline constexpr std::uint64_t excitation = 1;            // band-limited random base motion
inline constexpr std::uint64_t ambient = 2;               // + DOF index: broadband ambient, one per DOF
inline constexpr std::uint64_t gap_noise = 1000;          // + DOF index
inline constexpr std::uint64_t geophone_noise = 2000;     // + DOF index
inline constexpr std::uint64_t base_sensor_noise = 3000;  // + DOF index
}  // namespace streams

namespace detail {

// The ziggurat's layers for the standard normal density f(x) = exp(-x^2 / 2) (unnormalised): 128
// layers of equal area v, the base layer (index 0) a rectangle of height f(r) plus the tail beyond
// r. x[i] is layer i's right edge (x[1] = r, x[128] = 0), ratio[i] = x[i + 1] / x[i] the part of
// layer i that lies wholly under the curve.
struct ZigguratTables {
  static constexpr int layers = 128;
  static constexpr double r = 3.442619855899;       // the base layer's edge for 128 layers
  static constexpr double v = 9.91256303526217e-3;  // the area of each layer
  double x[layers + 1];
  double ratio[layers];
  ZigguratTables() {
    double f = std::exp(-0.5 * r * r);
    x[0] = v / f;  // the base layer as a rectangle of the same area
    x[1] = r;
    x[layers] = 0.0;
    for (int i = 2; i < layers; ++i) {
      x[i] = std::sqrt(-2.0 * std::log(v / x[i - 1] + f));
      f = std::exp(-0.5 * x[i] * x[i]);
    }
    for (int i = 0; i < layers; ++i) ratio[i] = x[i + 1] / x[i];
  }
};

inline const ZigguratTables& ziggurat_tables() {
  static const ZigguratTables t;
  return t;
}

}  // namespace detail

// Uniform and standard normal variates from xoshiro256**.
class NormalSource {
 public:
  explicit NormalSource(std::uint64_t seed = 1) : zig_(&detail::ziggurat_tables()) { this->seed(seed); }

  void seed(std::uint64_t s) {
    for (std::uint64_t& w : state_) {  // splitmix64 fills the state (never all zero)
      s += 0x9E3779B97F4A7C15ull;
      std::uint64_t z = s;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      w = z ^ (z >> 31);
    }
  }

  // The next 64 random bits.
  std::uint64_t bits() {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  // Uniform on (0, 1]: the top 53 bits, offset by one so that log() never sees 0.
  double uniform() { return static_cast<double>((bits() >> 11) + 1) * 0x1.0p-53; }

  // Uniform on [-1, 1), 54 bits.
  double symmetric_uniform() {
    return static_cast<double>(static_cast<std::int64_t>(bits() >> 10) - (std::int64_t(1) << 53)) * 0x1.0p-53;
  }

  double normal() {
    const detail::ZigguratTables& z = *zig_;
    for (;;) {
      const std::uint64_t b = bits();
      const int i = static_cast<int>(b & 0x7F);  // the layer, from bits the uniform does not use
      const double u = static_cast<double>(static_cast<std::int64_t>(b >> 11) - (std::int64_t(1) << 52)) * 0x1.0p-52;
      if (std::abs(u) < z.ratio[i]) return u * z.x[i];  // inside the layer's core: accept
      if (i == 0) return tail(u < 0.0);
      // The wedge between the core and the curve: accept under the curve.
      const double x = u * z.x[i];
      const double f0 = std::exp(-0.5 * (z.x[i] * z.x[i] - x * x));
      const double f1 = std::exp(-0.5 * (z.x[i + 1] * z.x[i + 1] - x * x));
      if (f1 + uniform() * (f0 - f1) < 1.0) return x;
    }
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

  // Beyond r (Marsaglia 1964): x = -ln(u1) / r, accepted when -2 ln(u2) >= x^2.
  double tail(bool negative) {
    const double r = detail::ZigguratTables::r;
    double x, y;
    do {
      x = std::log(uniform()) / r;
      y = std::log(uniform());
    } while (-2.0 * y < x * x);
    return negative ? x - r : r - x;
  }

  std::uint64_t state_[4];
  const detail::ZigguratTables* zig_;
};

}  // namespace skyreach::sim
