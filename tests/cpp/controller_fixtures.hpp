// Controller configurations and input streams shared by the C++ tests.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Core>

#include <skyreach/controller.hpp>

namespace skyreach_test {

// n DOF, r >= n actuators, the given structures (same for K, C, M), friction on, and (full_gain)
// a full SPD P: the block gains of the paper on the diagonal with small symmetric couplings.
template <int N, int R, int P>
skyreach::ControllerConfig<N, R, P> make_config(Eigen::Index n, Eigen::Index r, skyreach::Structure st, bool full_gain,
                                                std::uint32_t seed = 7) {
  using namespace skyreach;
  const RegressorLayout layout{st, st, st, true};
  const Eigen::Index p = layout.parameter_count(static_cast<int>(n));
  auto c = ControllerConfig<N, Dynamic, Dynamic>::paper(n);
  ControllerConfig<N, R, P> out;
  out.sample_rate_hz = c.sample_rate_hz;
  out.target_frequency_hz = c.target_frequency_hz;
  out.target_damping = c.target_damping;
  out.geophone_frequency_hz = c.geophone_frequency_hz;
  out.geophone_damping = c.geophone_damping;
  out.corrected_frequency_hz = c.corrected_frequency_hz;
  out.corrected_damping = c.corrected_damping;
  out.kd = c.kd;
  out.structure = layout;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(n, r);
  B.leftCols(n).setIdentity();
  for (Eigen::Index j = n; j < r; ++j)
    for (Eigen::Index i = 0; i < n; ++i) B(i, j) = 0.5 * uni(rng);
  out.B = B;
  Eigen::VectorXd g(p);
  block_gains(n, layout, ControllerConfig<N, Dynamic, Dynamic>::paper_block_gains, g);
  Eigen::MatrixXd S = Eigen::MatrixXd::Identity(p, p);
  if (full_gain) {
    const double coupling = 0.5 / static_cast<double>(p);  // Gershgorin: row sums < 0.5, so S is SPD
    for (Eigen::Index i = 0; i < p; ++i)
      for (Eigen::Index j = i + 1; j < p; ++j) S(i, j) = S(j, i) = coupling * uni(rng);
  }
  const Eigen::VectorXd sq = g.cwiseSqrt();
  out.P = sq.asDiagonal() * S * sq.asDiagonal();
  out.initial_estimates = Eigen::VectorXd::Zero(p);
  out.output_min = Eigen::VectorXd::Constant(r, -10.0);
  out.output_max = Eigen::VectorXd::Constant(r, 10.0);
  return out;
}

// A realistic measurement stream: 10 Hz base motion seen through the gap sensor and a geophone-like
// velocity, with noise, occasional NaN samples (fault path) and velocity spikes (saturation path).
struct InputStream {
  Eigen::MatrixXd d, g;  // samples x n

  InputStream(Eigen::Index samples, Eigen::Index n, double fs, std::uint32_t seed = 3) : d(samples, n), g(samples, n) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, 1.0);
    const double w = 2.0 * 3.14159265358979323846 * 10.0;
    for (Eigen::Index k = 0; k < samples; ++k) {
      const double t = static_cast<double>(k) / fs;
      for (Eigen::Index i = 0; i < n; ++i) {
        const double ph = 0.3 * static_cast<double>(i);
        d(k, i) = -5e-6 * std::sin(w * t + ph) + 2e-8 * noise(rng);
        g(k, i) = 4e-6 * std::cos(w * t + ph) + 3e-8 * noise(rng);
      }
      if (k % 100003 == 50000) d(k, 0) = std::numeric_limits<double>::quiet_NaN();
      if (k % 100003 == 70000) g(k, n - 1) = std::numeric_limits<double>::infinity();
      if (k % 200011 == 90000) g(k, 0) = 0.05;  // ~150 V demanded: saturates
    }
  }
};

}  // namespace skyreach_test
