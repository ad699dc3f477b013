// Cubic Hermite interpolation of the base motion between control samples.
//
// The base motion is known at the control rate as displacement and velocity; the plant is
// integrated at a finer rate, so the integrator needs x0(t) and x0'(t) in between. A cubic that
// matches both at both ends is the unique C1 interpolant; its derivative is used as the velocity, so
// the velocity seen by the plant is exactly the derivative of the displacement it sees. For a sine of
// angular frequency w sampled at T the displacement error is about (w T)^4 / 384 of the amplitude
// (4e-12 for 10 Hz at 10 kHz).
#pragma once

namespace skyreach::sim {

struct HermiteSegment {
  double a = 0.0, b = 0.0, c = 0.0, d = 0.0;  // x(tau) = a + b tau + c tau^2 + d tau^3, tau in [0, 1]
  double inv_T = 1.0;

  // Ends (x0, v0) at tau = 0 and (x1, v1) at tau = 1, over a segment of duration T.
  void fit(double x0, double v0, double x1, double v1, double T) {
    const double s0 = v0 * T, s1 = v1 * T;
    a = x0;
    b = s0;
    c = 3.0 * (x1 - x0) - 2.0 * s0 - s1;
    d = 2.0 * (x0 - x1) + s0 + s1;
    inv_T = 1.0 / T;
  }

  double position(double tau) const { return a + tau * (b + tau * (c + tau * d)); }
  double velocity(double tau) const { return (b + tau * (2.0 * c + tau * 3.0 * d)) * inv_T; }
};

}  // namespace skyreach::sim
