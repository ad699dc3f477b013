// band_limited_noise.hpp's definitions (see linkage.hpp): the filter's design and discretisation.
#pragma once

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "band_limited_noise.hpp"
#include "matrix_exponential.hpp"

namespace skyreach::sim {

SKYREACH_SIM_LINKAGE void BandLimitedNoise::configure(double low_hz, double high_hz, double rms,
                                                      double sample_rate_hz) {
  wl_ = 2.0 * pi * low_hz;
  wh_ = 2.0 * pi * high_hz;
  rms_ = rms;
  const double r2 = std::sqrt(2.0);
  // States [y1, y1', y2, y2', p, p']: y1 = LP(zeta_lp1) w, y2 = LP(zeta_lp2) y1,
  // p = w_l^2 / (s^2 + sqrt2 w_l s + w_l^2) y2, and the high-pass output x = y2 - p - (sqrt2/w_l) p'.
  Mat A = Mat::Zero();
  A(0, 1) = 1.0;
  A(1, 0) = -wh_ * wh_;
  A(1, 1) = -2.0 * zeta_lp1 * wh_;
  A(2, 3) = 1.0;
  A(3, 0) = wh_ * wh_;
  A(3, 2) = -wh_ * wh_;
  A(3, 3) = -2.0 * zeta_lp2 * wh_;
  A(4, 5) = 1.0;
  A(5, 2) = wl_ * wl_;
  A(5, 4) = -wl_ * wl_;
  A(5, 5) = -r2 * wl_;
  Vec B = Vec::Zero();
  B(1) = wh_ * wh_;
  cd_ << 0.0, 0.0, 1.0, 0.0, -1.0, -r2 / wl_;
  // x' = y2' - p' - (sqrt2/w_l) p'' with p'' = w_l^2 (y2 - p) - sqrt2 w_l p'; equals cd A (cd B = 0).
  cv_ << 0.0, 0.0, -r2 * wl_, 1.0, r2 * wl_, 1.0;
  a_ = A;
  b_ = B;

  // Zero-order-hold discretisation: exp([[A, B], [0, 0]] T) = [[Ad, Bd], [0, 1]].
  const double T = 1.0 / sample_rate_hz;
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(kStates + 1, kStates + 1);
  aug.topLeftCorner(kStates, kStates) = A * T;
  aug.topRightCorner(kStates, 1) = B * T;
  const Eigen::MatrixXd e = expm(aug);
  ad_ = e.topLeftCorner(kStates, kStates);
  bd_ = e.topRightCorner(kStates, 1);

  // Stationary covariance for unit input variance: P = Ad P Ad^T + Bd Bd^T, i.e.
  // (I - Ad (x) Ad) vec(P) = vec(Bd Bd^T).
  constexpr int K = kStates * kStates;
  Eigen::MatrixXd lhs = Eigen::MatrixXd::Identity(K, K);
  for (int i = 0; i < kStates; ++i)
    for (int j = 0; j < kStates; ++j) lhs.block(kStates * i, kStates * j, kStates, kStates) -= ad_(i, j) * ad_;
  const Mat q = bd_ * bd_.transpose();
  const Eigen::VectorXd vq = Eigen::Map<const Eigen::VectorXd>(q.data(), K);
  const Eigen::VectorXd vp = lhs.fullPivLu().solve(vq);
  Mat P = Eigen::Map<const Mat>(vp.data());
  P = 0.5 * (P + P.transpose());
  const double var = cd_ * P * cd_.transpose();
  gain_ = var > 0.0 ? rms / std::sqrt(var) : 0.0;
  // Square root of P (robust to rounding: eigen-decomposition, negative eigenvalues clipped).
  Eigen::SelfAdjointEigenSolver<Mat> es(P);
  root_ = es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  state_.setZero();
}

}  // namespace skyreach::sim
