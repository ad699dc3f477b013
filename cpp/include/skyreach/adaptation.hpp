// Gradient adaptation law of eq. (12): a-hat' = -P Y^T sigma, which with the control law (10) makes
// V' = -sigma^T k_d sigma (eq. 13). Discretised by forward Euler at the control rate:
//   a-hat[k+1] = a-hat[k] - T P Y^T sigma[k].
// P is symmetric positive definite; a diagonal P (the paper's diag(1e14, 1e10, 3e8, 1e3)) takes an
// O(p) path, a full P an O(p^2) one.
#pragma once

#include <cmath>
#include <limits>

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
        !fit_size(step_gain_, p, p) || !fit_size(next_, p, 1))
      return false;
    estimates_.setZero();
    initial_.setZero();
    next_.setZero();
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
    // What the controller stores, in its own precision: a-hat(0), and T P (the diagonal must stay a
    // normal nonzero number, or that parameter would silently stop adapting).
    const Matrix<double, P, P> tg = T * g;
    s = check_all_in_precision<Scalar>("initial_estimates", initial, "a-hat(0)", false);
    if (!s) return s;
    s = check_all_in_precision<Scalar>("P", tg.diagonal(), "T P diagonal (T = 1/sample_rate_hz)", true);
    if (!s) return s;
    for (Eigen::Index i = 0; i < p; ++i)  // T P may already underflow to 0 in double
      if (!(std::abs(static_cast<Scalar>(tg(i, i))) >= std::numeric_limits<Scalar>::min()))
        return ConfigStatus::error(ConfigCode::InvalidRange, "P",
                                   "T P diagonal[%d] = %g / sample_rate_hz is below the controller's %s smallest "
                                   "normal number %g: that parameter would not adapt; raise P or use precision "
                                   "double",
                                   static_cast<int>(i), g(i, i), scalar_name<Scalar>(),
                                   static_cast<double>(std::numeric_limits<Scalar>::min()));
    if (!diagonal_) {
      s = check_all_in_precision<Scalar>("P", tg, "T P (T = 1/sample_rate_hz)", false);
      if (!s) return s;
    }
    for (Eigen::Index i = 0; i < p; ++i)
      if (!(std::abs(static_cast<Scalar>(initial(i))) <= overflow_threshold<Scalar>()))
        return ConfigStatus::error(ConfigCode::InvalidRange, "initial_estimates",
                                   "a-hat(0)[%d] = %g is within 2^10 of the largest finite %s (%g): the "
                                   "controller would treat it as an overflow; rescale it",
                                   static_cast<int>(i), static_cast<double>(initial(i)), scalar_name<Scalar>(),
                                   static_cast<double>(std::numeric_limits<Scalar>::max()));
    step_gain_ = tg.template cast<Scalar>();
    step_gain_diag_ = tg.diagonal().template cast<Scalar>();
    initial_ = initial.template cast<Scalar>();
    estimates_ = initial_;
    return ConfigStatus::success();
  }

  // Applies one step given grad = Y^T sigma. Returns false (and leaves a-hat untouched) if the new
  // a-hat would not be finite or the sum of its magnitudes would come within 2^10 of overflow:
  // a-hat is always finite.
  template <typename Grad>
  bool update(const Eigen::MatrixBase<Grad>& grad) noexcept {
    if (diagonal_)
      next_ = estimates_ - step_gain_diag_.cwiseProduct(grad);
    else
      next_.noalias() = estimates_ - step_gain_ * grad;
    // One comparison for all p: the sum of |a-hat| is NaN or Inf if any entry is (false for NaN).
    if (!(magnitude_sum(next_) <= overflow_threshold<Scalar>())) return false;
    estimates_ = next_;
    return true;
  }

  void reset() noexcept { estimates_ = initial_; }
  // Zeroes the scratch of a refused update (it may hold the non-finite values that were refused).
  void clear_scratch() noexcept { next_.setZero(); }

  const ParamVec& estimates() const { return estimates_; }
  ParamVec& estimates() { return estimates_; }
  const ParamVec& initial_estimates() const { return initial_; }
  bool diagonal_gain() const { return diagonal_; }

 private:
  ParamVec estimates_, initial_, step_gain_diag_, next_;
  GainMat step_gain_;
  bool diagonal_ = true;
};

}  // namespace skyreach
