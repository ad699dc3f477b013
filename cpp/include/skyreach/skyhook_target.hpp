// The skyhook target (eq. 2) and the stability of the loop on the manifold with a geophone (eq. 17).
//
// Target, per degree of freedom:  x'' + cbar x' + kbar (x - x0) = 0,  kbar = omega_s^2,
// cbar = 2 zeta_s omega_s (K-bar and C-bar of eq. 2 are diagonal: one skyhook per coordinate).
#pragma once

#include <cmath>
#include <complex>

#include <Eigen/Core>

#include "filters.hpp"

namespace skyreach {

struct SkyhookTarget {
  double omega = 0.0;  // omega_s, rad/s
  double zeta = 0.0;   // zeta_s

  static SkyhookTarget from_hz(double f_hz, double zeta) { return {2.0 * pi * f_hz, zeta}; }

  double kbar() const { return omega * omega; }       // K-bar entry
  double cbar() const { return 2.0 * zeta * omega; }  // C-bar entry

  // Ideal skyhook transmissibility x/x0 = kbar / (s^2 + cbar s + kbar).
  std::complex<double> transmissibility(double f_hz) const {
    const std::complex<double> s(0.0, 2.0 * pi * f_hz);
    return kbar() / ((s + cbar()) * s + kbar());
  }

  // x/x0 of the target as a filter: the low-pass kbar/(s^2 + cbar s + kbar).
  SectionDesign displacement_filter() const { return design::lowpass2(omega, zeta); }
};

// Classical passive isolator of Fig. 1(b): x/x0 = (c s + k) / (s^2 + c s + k), c = 2 zeta omega, k = omega^2.
inline std::complex<double> classical_transmissibility(double omega, double zeta, double f_hz) {
  const std::complex<double> s(0.0, 2.0 * pi * f_hz);
  const double c = 2.0 * zeta * omega, k = omega * omega;
  return (c * s + k) / ((s + c) * s + k);
}

// Eq. (17): the dynamics on the manifold sigma-hat = 0 (eq. 16) with a geophone of corner omega_g and
// damping zeta_g are stable iff  omega_s/omega_g > zeta_s/zeta_g + zeta_g/zeta_s.
struct GeophoneStability {
  double ratio = 0.0;  // omega_s / omega_g
  double bound = 0.0;  // zeta_s/zeta_g + zeta_g/zeta_s
  bool stable() const { return ratio > bound; }
  double margin() const { return ratio / bound; }  // > 1 when stable
};

inline GeophoneStability geophone_stability(const SkyhookTarget& target, double omega_g, double zeta_g) {
  return {target.omega / omega_g, target.zeta / zeta_g + zeta_g / target.zeta};
}

// Characteristic polynomial on the manifold with the geophone, highest power first:
// s^4 + cbar s^3 + kbar s^2 + 2 zeta_g omega_g kbar s + kbar omega_g^2.
inline Eigen::Matrix<double, 5, 1> manifold_characteristic_polynomial(const SkyhookTarget& t, double omega_g,
                                                                      double zeta_g) {
  Eigen::Matrix<double, 5, 1> c;
  c << 1.0, t.cbar(), t.kbar(), 2.0 * zeta_g * omega_g * t.kbar(), t.kbar() * omega_g * omega_g;
  return c;
}

// x/x0 on the manifold with the geophone (eq. 16 with x0 as input):
// kbar (s^2 + 2 zeta_g omega_g s + omega_g^2) / (s^3 (s + cbar) + kbar (s^2 + 2 zeta_g omega_g s + omega_g^2)).
inline std::complex<double> manifold_transmissibility(const SkyhookTarget& t, double omega_g, double zeta_g,
                                                      double f_hz) {
  const std::complex<double> s(0.0, 2.0 * pi * f_hz);
  const std::complex<double> g = (s + 2.0 * zeta_g * omega_g) * s + omega_g * omega_g;
  return t.kbar() * g / (s * s * s * (s + t.cbar()) + t.kbar() * g);
}

}  // namespace skyreach
