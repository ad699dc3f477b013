// A band-limited (not white) Gaussian random process with an exact derivative, for base motion.
//
// Real base motion under a reaction-mass shaker is coloured by the bench and the shaker's bandwidth
// (the paper, section III). Here the displacement is white noise through a shaping filter
//
//     H(s) = LP4(s; w_h) * s^2 / (s^2 + sqrt2 w_l s + w_l^2)
//
// a fourth-order Butterworth low-pass at band_high (two sections, zeta = cos 67.5 deg and cos 22.5
// deg) followed by a second-order Butterworth high-pass at band_low: flat between, 80 dB/decade above
// and 40 dB/decade below. The low-pass comes first, so the noise is integrated four times before it
// reaches the displacement: displacement, velocity and acceleration are continuous, the velocity is
// an exact linear read-out of the filter state (no direct noise term), and the record is smooth
// enough for the cubic Hermite interpolation between samples (hermite.hpp). (A second-order
// low-pass would leave the acceleration white: the velocity would then be rough, with a PSD falling
// only as f^-2 up to the Nyquist frequency.)
//
// The noise is held over each sample (as a DAC driving a shaker would) and the filter is discretised
// exactly for that input (zero-order hold, by matrix exponential). The input variance is chosen from
// the stationary covariance (discrete Lyapunov equation) so that the displacement has exactly the
// requested rms, and the initial state is drawn from that covariance: the record is stationary from
// its first sample, with no start-up transient.
#pragma once

#include <cmath>
#include <complex>

#include <Eigen/Core>

#include "../filters.hpp"
#include "linkage.hpp"
#include "matrix_exponential.hpp"
#include "random.hpp"

namespace skyreach::sim {

class BandLimitedNoise {
 public:
  static constexpr int kStates = 6;
  using Mat = Eigen::Matrix<double, kStates, kStates>;
  using Vec = Eigen::Matrix<double, kStates, 1>;
  using Row = Eigen::Matrix<double, 1, kStates>;

  // Damping ratios of the fourth-order Butterworth low-pass sections.
  static constexpr double zeta_lp1 = 0.38268343236508977;  // cos(67.5 deg)
  static constexpr double zeta_lp2 = 0.92387953251128674;  // cos(22.5 deg)

  // low_hz < high_hz, both > 0, rms >= 0, sample_rate_hz > 0: checked by ExcitationConfig::validate().
  SKYREACH_SIM_LINKAGE void configure(double low_hz, double high_hz, double rms, double sample_rate_hz);

  // Draws the initial state from the stationary distribution.
  void start(NormalSource& rng) {
    Vec xi;
    for (int i = 0; i < kStates; ++i) xi(i) = rng.normal();
    state_ = gain_ * (root_ * xi);
  }

  // Outputs at the current sample, then advances one sample.
  void next(NormalSource& rng, double& displacement, double& velocity) {
    displacement = cd_.dot(state_);
    velocity = cv_.dot(state_);
    state_ = ad_ * state_ + bd_ * (gain_ * rng.normal());
  }

  double rms() const { return rms_; }

  // Displacement power-spectrum shape |H(j 2 pi f)|^2 (1 in the pass band).
  double shape(double f_hz) const {
    const std::complex<double> s(0.0, 2.0 * pi * f_hz);
    const double r2 = std::sqrt(2.0);
    const std::complex<double> h = wh_ * wh_ / ((s + 2.0 * zeta_lp1 * wh_) * s + wh_ * wh_) * wh_ * wh_ /
                                   ((s + 2.0 * zeta_lp2 * wh_) * s + wh_ * wh_) * (s * s) /
                                   ((s + r2 * wl_) * s + wl_ * wl_);
    return std::norm(h);
  }

  // The continuous model (for analysis and tests): s' = A s + B w, x = cd s, x' = cv s.
  const Mat& A() const { return a_; }
  const Vec& B() const { return b_; }
  const Row& displacement_readout() const { return cd_; }
  const Row& velocity_readout() const { return cv_; }

 private:
  double wl_ = 1.0, wh_ = 2.0, rms_ = 0.0, gain_ = 0.0;
  Mat a_ = Mat::Zero(), ad_ = Mat::Identity(), root_ = Mat::Zero();
  Vec b_ = Vec::Zero(), bd_ = Vec::Zero(), state_ = Vec::Zero();
  Row cd_ = Row::Zero(), cv_ = Row::Zero();
};

}  // namespace skyreach::sim

#if !defined(SKYREACH_SIM_COMPILED)
#include "band_limited_noise_impl.hpp"
#endif
