// matrix_exponential.hpp's definitions (see linkage.hpp).
#pragma once

#include <cmath>
#include <limits>

#include "matrix_exponential.hpp"

namespace skyreach::sim {

namespace detail {

// Diagonal D (powers of two, so exact) with D^-1 A D of rows and columns of similar norms (the
// Parlett-Reinsch iteration): the sensor filters' states p and p' differ in scale by w (~2e4 for
// 3 kHz), which would otherwise cost the series accuracy through many squarings.
SKYREACH_SIM_LINKAGE Eigen::VectorXd balancing_scale(const Eigen::MatrixXd& A) {
  const Eigen::Index n = A.rows();
  Eigen::VectorXd d = Eigen::VectorXd::Ones(n);
  Eigen::MatrixXd B = A;
  for (int sweep = 0; sweep < 30; ++sweep) {
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double c = B.col(i).cwiseAbs().sum() - std::abs(B(i, i));
      const double r = B.row(i).cwiseAbs().sum() - std::abs(B(i, i));
      if (c == 0.0 || r == 0.0) continue;
      double f = 1.0;
      double cc = c, rr = r;
      while (cc < rr / 2.0) {
        cc *= 2.0;
        rr /= 2.0;
        f *= 2.0;
      }
      while (cc >= rr * 2.0) {
        cc /= 2.0;
        rr *= 2.0;
        f /= 2.0;
      }
      if ((c + r) * 0.95 > cc + rr) {
        changed = true;
        d(i) *= f;
        B.col(i) *= f;
        B.row(i) /= f;
      }
    }
    if (!changed) break;
  }
  return d;
}

}  // namespace detail

// exp(A): balanced, scaled by 2^-s to a norm <= 0.5, 20 Taylor terms (remainder < 1e-26), squared s times.
SKYREACH_SIM_LINKAGE Eigen::MatrixXd expm(const Eigen::MatrixXd& A) {
  const Eigen::Index n = A.rows();
  if (n == 0) return A;
  const Eigen::VectorXd d = detail::balancing_scale(A);
  const Eigen::MatrixXd Ab = d.cwiseInverse().asDiagonal() * A * d.asDiagonal();
  const double norm = Ab.cwiseAbs().rowwise().sum().maxCoeff();
  // Not a real rig's dynamics (SimulationConfig::validate() refuses them first): no exponential.
  if (!(norm <= 1e15)) return Eigen::MatrixXd::Constant(n, n, std::numeric_limits<double>::quiet_NaN());
  int squarings = 0;
  if (norm > 0.5) squarings = static_cast<int>(std::ceil(std::log2(norm / 0.5)));
  const Eigen::MatrixXd As = Ab * std::ldexp(1.0, -squarings);
  Eigen::MatrixXd term = Eigen::MatrixXd::Identity(n, n), sum = term;
  for (int k = 1; k <= 20; ++k) {
    term = (term * As) / static_cast<double>(k);
    sum += term;
  }
  for (int i = 0; i < squarings; ++i) sum = sum * sum;
  return d.asDiagonal() * sum * d.cwiseInverse().asDiagonal();
}

// Covariance after h of the state of x' = A x + B n(t), x(0) = 0, n white with intensity S
// (E n(t) n(s)^T = S delta(t - s); one-sided density rho gives S = rho^2 / 2): Van Loan (1978),
// exp([[-A, B S B^T], [0, A^T]] h) = [[., F12], [0, F22]], Q = F22^T F12.
SKYREACH_SIM_LINKAGE Eigen::MatrixXd white_noise_covariance(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                                            const Eigen::MatrixXd& S, double h) {
  const Eigen::Index n = A.rows();
  Eigen::MatrixXd V = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  V.topLeftCorner(n, n) = -A * h;
  V.topRightCorner(n, n) = B * S * B.transpose() * h;
  V.bottomRightCorner(n, n) = A.transpose() * h;
  const Eigen::MatrixXd F = expm(V);
  Eigen::MatrixXd Q = F.bottomRightCorner(n, n).transpose() * F.topRightCorner(n, n);
  return 0.5 * (Q + Q.transpose());
}

}  // namespace skyreach::sim
