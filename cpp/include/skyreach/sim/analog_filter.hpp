// Analog (continuous-time) second-order sections of the sensor chain, integrated at the fine rate
// together with the plant, so that aliasing and the sensors' phase lag are those of the real
// hardware rather than of a discretisation at the control rate.
//
// Both sections share one low-pass core in states (p, p'), scaled so that p equals the input at DC
// (as filters.hpp does for the discrete sections):
//
//     p'' + 2 zeta w p' + w^2 p = w^2 u                     low-pass w^2 / (s^2 + 2 zeta w s + w^2)
//
// The geophone of eq. (15), s^2 / (s^2 + 2 zeta_g w_g s + w_g^2) acting on the absolute velocity v,
// is 1 minus the low-pass and the band-pass parts of the same core, so it needs no acceleration
// input:  y = v - p - (2 zeta_g / w_g) p'  with p driven by v.
#pragma once

#include <complex>

#include "../filters.hpp"

namespace skyreach::sim {

struct AnalogLowpass2 {
  double omega = 0.0;  // rad/s
  double zeta = 0.0;

  // (p, q = p') derivative for input u.
  void derivative(double p, double q, double u, double& dp, double& dq) const {
    dp = q;
    dq = omega * omega * (u - p) - 2.0 * zeta * omega * q;
  }

  // H(j 2 pi f) = w^2 / (w^2 - (2 pi f)^2 + j 2 zeta w 2 pi f).
  std::complex<double> response(double f_hz) const {
    const std::complex<double> s(0.0, 2.0 * pi * f_hz);
    return omega * omega / ((s + 2.0 * zeta * omega) * s + omega * omega);
  }
};

// Eq. (15): the geophone's reading per unit absolute velocity.
struct AnalogGeophone {
  AnalogLowpass2 core;  // resonance omega_g, damping zeta_g

  // Reading for velocity v and core state (p, q).
  double output(double v, double p, double q) const { return v - p - 2.0 * core.zeta / core.omega * q; }

  void derivative(double p, double q, double v, double& dp, double& dq) const { core.derivative(p, q, v, dp, dq); }

  std::complex<double> response(double f_hz) const {
    const std::complex<double> s(0.0, 2.0 * pi * f_hz);
    return s * s / ((s + 2.0 * core.zeta * core.omega) * s + core.omega * core.omega);
  }
};

}  // namespace skyreach::sim
