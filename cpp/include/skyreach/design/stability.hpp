// Design-time stability oracles for the skyhook target and its manifold (section III, eq. 17):
// Routh-Hurwitz, polynomial roots, the manifold's closed-loop poles. They allocate and pull in
// <Eigen/Eigenvalues>, so they live outside the real-time headers: configure() checks eq. (17) in
// closed form (skyhook_target.hpp's geophone_stability); these are the independent checks the
// tests and the Python design helpers use.
#pragma once

#include <complex>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "../skyhook_target.hpp"

namespace skyreach {

// Routh-Hurwitz test of a real polynomial (highest power first, leading coefficient > 0): true iff
// every root has a negative real part. Returns false on a zero in the first column (marginal or
// unstable), which is the conservative answer for a stability check.
template <int Size>
bool routh_hurwitz_stable(const Eigen::Matrix<double, Size, 1>& coeffs) {
  const int n = static_cast<int>(coeffs.size()) - 1;  // degree
  if (n < 1 || !(coeffs(0) > 0.0)) return false;
  const int cols = n / 2 + 1;
  Eigen::MatrixXd table = Eigen::MatrixXd::Zero(n + 1, cols + 1);
  for (int j = 0; j <= n; ++j) table(j % 2, j / 2) = coeffs(j);
  for (int i = 2; i <= n; ++i) {
    const double pivot = table(i - 1, 0);
    if (!(std::abs(pivot) > 0.0)) return false;
    for (int j = 0; j < cols; ++j)
      table(i, j) = (pivot * table(i - 2, j + 1) - table(i - 2, 0) * table(i - 1, j + 1)) / pivot;
  }
  for (int i = 0; i <= n; ++i)
    if (!(table(i, 0) > 0.0)) return false;
  return true;
}

// Roots of a real polynomial (highest power first) as eigenvalues of its companion matrix.
template <int Size>
Eigen::Matrix<std::complex<double>, Size - 1, 1> polynomial_roots(const Eigen::Matrix<double, Size, 1>& coeffs) {
  constexpr int n = Size - 1;
  Eigen::Matrix<double, n, n> companion = Eigen::Matrix<double, n, n>::Zero();
  for (int j = 0; j < n; ++j) companion(0, j) = -coeffs(j + 1) / coeffs(0);
  for (int i = 1; i < n; ++i) companion(i, i - 1) = 1.0;
  Eigen::EigenSolver<Eigen::Matrix<double, n, n>> es(companion, false);
  return es.eigenvalues();
}

// Closed-loop poles of the manifold dynamics with the geophone (one DOF).
inline Eigen::Matrix<std::complex<double>, 4, 1> manifold_poles(const SkyhookTarget& t, double omega_g, double zeta_g) {
  return polynomial_roots<5>(manifold_characteristic_polynomial(t, omega_g, zeta_g));
}

}  // namespace skyreach
