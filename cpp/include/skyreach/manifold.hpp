// The dynamic manifold of eq. (3)/(16):  sigma = v-hat + z,  z = (sI + C-bar)^-1 K-bar (x - x0),
// i.e. z' = -C-bar z + K-bar d with d = x - x0 from the gap sensor and v-hat the corrected geophone
// velocity. C-bar and K-bar are diagonal, so each DOF has its own first-order integrator.
//
// z is integrated by the trapezoidal rule in delta form (as the filters are, see filters.hpp) with
// z itself as the state, so that engage() can set z = -v-hat and make sigma = v-hat + z exactly 0
// (IEEE: a + (-a) == 0): the paper's transient guarantee "choose its initial state such that
// sigma(t = 0) = 0".
//
// z also gives the regressor's mass column without differentiation:
//   K-bar s/(s + C-bar) d = s z = K-bar d - C-bar z,  so  Y_m = -(K-bar d - C-bar z) = C-bar z - K-bar d.
#pragma once

#include <Eigen/Core>

#include "skyhook_target.hpp"
#include "status.hpp"
#include "types.hpp"
#include "validation.hpp"

namespace skyreach {

template <typename Scalar, int N>
class DynamicManifold {
 public:
  using Vec = Vector<Scalar, N>;

  DynamicManifold() {
    if constexpr (N != Dynamic) resize(N);
  }

  bool resize(Eigen::Index n) {
    if (!fit_size(z_, n, 1) || !fit_size(d_prev_, n, 1) || !fit_size(g_, n, 1) || !fit_size(h_, n, 1) ||
        !fit_size(kbar_, n, 1) || !fit_size(cbar_, n, 1))
      return false;
    z_.setZero();
    d_prev_.setZero();
    return true;
  }

  // Channel i follows target t at the sample rate; the target is validated by the caller
  // (controller), the coefficients here: each must be finite and nonzero in Scalar (`field` names
  // the target).
  ConfigStatus configure_channel(Eigen::Index i, const SkyhookTarget& t, double sample_rate_hz,
                                 const char* field = "target_frequency_hz") {
    const double T = 1.0 / sample_rate_hz;
    const double m = 1.0 / (1.0 + t.cbar() * T / 2.0);
    const double c[4] = {-m * t.cbar() * T, m * t.kbar() * T / 2.0, t.kbar(), t.cbar()};
    const char* what[4] = {"manifold coefficient -C-bar T/(1 + C-bar T/2)",
                           "manifold coefficient K-bar T/2/(1 + C-bar T/2)", "K-bar = omega_s^2",
                           "C-bar = 2 zeta_s omega_s"};
    for (int k = 0; k < 4; ++k) {
      ConfigStatus s = check_in_precision<Scalar>(field, c[k], what[k], true);
      if (!s) return s;
    }
    g_(i) = static_cast<Scalar>(c[0]);  // z += g z + h (d[k-1] + d[k])
    h_(i) = static_cast<Scalar>(c[1]);
    kbar_(i) = static_cast<Scalar>(c[2]);
    cbar_(i) = static_cast<Scalar>(c[3]);
    return ConfigStatus::success();
  }

  // Advances z with the new relative displacement d[k]; z passes flush_tiny() (never subnormal).
  template <typename D>
  void step(const Eigen::MatrixBase<D>& d) noexcept {
    const Scalar tiny = flush_offset<Scalar>();
    for (Eigen::Index i = 0; i < z_.size(); ++i) {
      z_(i) = flush_tiny(z_(i) + (g_(i) * z_(i) + h_(i) * (d_prev_(i) + d(i))), tiny);
      d_prev_(i) = d(i);
    }
  }

  // After a numeric fault: seated on the current sample (z = -v-hat, so sigma = 0) with d its
  // previous displacement, so the next step integrates from here.
  template <typename D, typename V>
  void restore(const Eigen::MatrixBase<D>& d, const Eigen::MatrixBase<V>& v_hat) noexcept {
    seat(v_hat);
    d_prev_ = d;
  }

  // Sum of |z|: NaN, Inf or huge if any z is (fixed cost).
  Scalar state_magnitude() const noexcept { return z_.cwiseAbs().sum(); }

  // Seats the manifold on the current measurement: z = -v-hat, so sigma = 0 exactly.
  template <typename V>
  void seat(const Eigen::MatrixBase<V>& v_hat) noexcept {
    for (Eigen::Index i = 0; i < z_.size(); ++i) z_(i) = -v_hat(i);
  }

  // sigma = v-hat + z (eq. 16).
  template <typename V, typename Out>
  void sigma(const Eigen::MatrixBase<V>& v_hat, Eigen::MatrixBase<Out> const& out) const noexcept {
    auto& o = const_cast<Eigen::MatrixBase<Out>&>(out);
    for (Eigen::Index i = 0; i < z_.size(); ++i) o(i) = v_hat(i) + z_(i);
  }

  // The regressor's mass-column signal C-bar z - K-bar d (= target acceleration on the manifold).
  template <typename D, typename Out>
  void mass_signal(const Eigen::MatrixBase<D>& d, Eigen::MatrixBase<Out> const& out) const noexcept {
    auto& o = const_cast<Eigen::MatrixBase<Out>&>(out);
    for (Eigen::Index i = 0; i < z_.size(); ++i) o(i) = cbar_(i) * z_(i) - kbar_(i) * d(i);
  }

  // Zeroes z and the stored displacement.
  void reset_zero() noexcept {
    z_.setZero();
    d_prev_.setZero();
  }

  const Vec& z() const { return z_; }
  Vec& z() { return z_; }

  // Every state (snapshots, snapshot.hpp); g, h, K-bar, C-bar are configuration.
  template <class V>
  void visit_state(V&& v) {
    v(z_);
    v(d_prev_);
  }

 private:
  Vec z_, d_prev_, g_, h_, kbar_, cbar_;
};

}  // namespace skyreach
