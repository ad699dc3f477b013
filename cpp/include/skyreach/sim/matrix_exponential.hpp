// Matrix exponentials for the simulator's exact discretisation (design time only: they allocate).
//
//   expm(A)                 exp(A) by balancing, scaling and squaring, and a Taylor series
//   white_noise_covariance  Q = int_0^h e^{A s} B S B^T e^{A^T s} ds, by Van Loan's block exponential
//
// Small dense matrices (the rig's blocks are at most a few dozen states), evaluated once per
// configuration, so a plain series is accurate and fast enough; scipy.linalg.expm's Pade method is
// what the tests compare it with.
#pragma once

#include <Eigen/Core>

#include "linkage.hpp"

namespace skyreach::sim {

namespace detail {
// Diagonal D (powers of two, so exact) with D^-1 A D of rows and columns of similar norms (the
// Parlett-Reinsch iteration).
SKYREACH_SIM_LINKAGE Eigen::VectorXd balancing_scale(const Eigen::MatrixXd& A);
}  // namespace detail

// exp(A): balanced, scaled by 2^-s to a norm <= 0.5, 20 Taylor terms (remainder < 1e-26), squared s
// times. NaN where the balanced norm exceeds 1e15 (no real rig's dynamics).
SKYREACH_SIM_LINKAGE Eigen::MatrixXd expm(const Eigen::MatrixXd& A);

// Covariance after h of the state of x' = A x + B n(t), x(0) = 0, n white with intensity S
// (E n(t) n(s)^T = S delta(t - s); one-sided density rho gives S = rho^2 / 2): Van Loan (1978).
SKYREACH_SIM_LINKAGE Eigen::MatrixXd white_noise_covariance(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                                            const Eigen::MatrixXd& S, double h);

}  // namespace skyreach::sim

#if !defined(SKYREACH_SIM_COMPILED)
#include "matrix_exponential_impl.hpp"
#endif
