// Gradient adaptation law of eq. (12): a-hat' = -P Y^T sigma, which with the control law (10) makes
// V' = -sigma^T k_d sigma (eq. 13). Discretised by forward Euler at the control rate:
//   a-hat[k+1] = a-hat[k] - T P Y^T sigma[k].
// P is symmetric positive definite; a diagonal P (the paper's diag(1e14, 1e10, 3e8, 1e3)) takes an
// O(p) path, a full P an O(p^2) one.
#pragma once

#include <Eigen/Core>

#include "status.hpp"
#include "types.hpp"
#include "validation.hpp"

namespace skyreach {

template <typename Scalar, int P>
class GradientAdaptation {
 public:
  using ParamVec = Vector<Scalar, P>;
  using GainMat = Matrix<Scalar, P, P>;

  GradientAdaptation() {
    if constexpr (P != Dynamic) resize(P);
  }

  bool resize(Eigen::Index p) {
    if (!fit_size(estimates_, p, 1) || !fit_size(initial_, p, 1) || !fit_size(step_gain_diag_, p, 1) ||
        !fit_size(step_gain_, p, p) || !fit_size(delta_, p, 1))
      return false;
    estimates_.setZero();
    initial_.setZero();
    delta_.setZero();
    return true;
  }

  // gain: P (p x p, SPD); initial: a-hat(0). Field names are those of ControllerConfig.
  template <typename G, typename A>
  ConfigStatus configure(const Eigen::MatrixBase<G>& gain, const Eigen::MatrixBase<A>& initial, double sample_rate_hz) {
    const Eigen::Index p = estimates_.size();
    ConfigStatus s = check_shape("P", gain, p, p);
    if (!s) return s;
    s = check_shape("initial_estimates", initial, p, 1);
    if (!s) return s;
    s = check_finite("initial_estimates", initial);
    if (!s) return s;
    const Matrix<double, P, P> g = gain.template cast<double>();
    Matrix<double, P, P> off = g;
    off.diagonal().setZero();
    diagonal_ = off.cwiseAbs().maxCoeff() == 0.0;
    if (diagonal_) {
      s = check_positive_entries("P", g.diagonal(), "P diagonal");
      if (!s) return s;
    } else {
      s = check_spd("P", g, "P");
      if (!s) return s;
    }
    const double T = 1.0 / sample_rate_hz;
    step_gain_ = (T * g).template cast<Scalar>();
    step_gain_diag_ = (T * g.diagonal()).template cast<Scalar>();
    initial_ = initial.template cast<Scalar>();
    estimates_ = initial_;
    return ConfigStatus::success();
  }

  // Applies one step given grad = Y^T sigma. Returns false (and leaves a-hat untouched) if the step
  // is not finite.
  template <typename Grad>
  bool update(const Eigen::MatrixBase<Grad>& grad) noexcept {
    if (diagonal_)
      delta_ = step_gain_diag_.cwiseProduct(grad);
    else
      delta_.noalias() = step_gain_ * grad;
    if (!delta_.allFinite()) return false;
    estimates_ -= delta_;
    return true;
  }

  void reset() noexcept { estimates_ = initial_; }

  const ParamVec& estimates() const { return estimates_; }
  ParamVec& estimates() { return estimates_; }
  const ParamVec& initial_estimates() const { return initial_; }
  bool diagonal_gain() const { return diagonal_; }

 private:
  ParamVec estimates_, initial_, step_gain_diag_, delta_;
  GainMat step_gain_;
  bool diagonal_ = true;
};

}  // namespace skyreach
