// Test support (analysis of the C++ tests' own records; Python's is skyreach.analysis). Least-squares
// phasor of one frequency in a sampled record: the complex amplitude X such that
// Re(X e^{j 2 pi f t_k}) best fits x_k over a window, fitted as a cos + b sin with the 2 x 2 normal
// equations (exact for any window length, not only whole periods). Used to compare the platform's
// and the skyhook's 10 Hz velocity as the paper's Fig. 4 does by eye.
#pragma once

#include <cmath>
#include <complex>

#include <Eigen/Core>

#include <skyreach/sample_count.hpp>
#include <skyreach/types.hpp>

namespace skyreach::testing {

// Phasor of frequency f_hz in column `col` of `record` over rows [first, last), rows sampled at
// t_k = k / sample_rate_hz. |X| is the amplitude, arg X the phase of a cosine.
template <typename Derived>
std::complex<double> phasor(const Eigen::DenseBase<Derived>& record, Eigen::Index col, double f_hz,
                            double sample_rate_hz, Eigen::Index first, Eigen::Index last) {
  double sxc = 0.0, sxs = 0.0, scc = 0.0, sss = 0.0, scs = 0.0;
  const double w = 2.0 * pi * f_hz / sample_rate_hz;
  for (Eigen::Index k = first; k < last; ++k) {
    const double th = w * static_cast<double>(k);
    const double c = std::cos(th), s = std::sin(th);
    const double x = static_cast<double>(record.derived().coeff(k, col));
    sxc += x * c;
    sxs += x * s;
    scc += c * c;
    sss += s * s;
    scs += c * s;
  }
  const double det = scc * sss - scs * scs;
  if (!(det > 0.0)) return {0.0, 0.0};
  const double a = (sxc * sss - sxs * scs) / det;  // cos coefficient
  const double b = (sxs * scc - sxc * scs) / det;  // sin coefficient
  return {a, -b};                                  // a cos + b sin = Re((a - j b) e^{j th})
}

// Amplitude |phasor| over the time window [t_first, t_last) seconds.
template <typename Derived>
double tone_amplitude(const Eigen::DenseBase<Derived>& record, Eigen::Index col, double f_hz, double sample_rate_hz,
                      double t_first, double t_last) {
  // Rows formed in double and clamped to the record before the cast (sample_count.hpp).
  const Eigen::Index k0 = clamped_index(first_sample_at_or_after(t_first, sample_rate_hz, 1e-9), record.rows());
  const Eigen::Index k1 = clamped_index(first_sample_at_or_after(t_last, sample_rate_hz, 1e-9), record.rows());
  return std::abs(phasor(record, col, f_hz, sample_rate_hz, k0, k1));
}

}  // namespace skyreach::testing
