// The skyhook reference model of eq. (2), in the relative coordinates the plant is measured in,
// driven by a measured base velocity v0m (what a model-reference controller needs and the paper's
// model-reaching one does not). Per DOF, with d_m = x_m - x0 and v_m = x_m':
//
//   d_m' = v_m - v0m
//   v_m' = -C-bar v_m - K-bar d_m          (x_m'' + C-bar x_m' + K-bar (x_m - x0) = 0)
//
// so v_m = K-bar/(s^2 + C-bar s + K-bar) v0m (the ideal skyhook's velocity) and
// d_m = -(s + C-bar)/(s^2 + C-bar s + K-bar) v0m.
//
// Realisation: the filters' (filters.hpp) trapezoidal rule in delta form,
//   x[k] = x[k-1] + G x[k-1] + H (v0m[k-1] + v0m[k]),  G = (I - A T/2)^-1 A T,  H = (I - A T/2)^-1 B T/2,
// with the physical states x = (d_m, v_m) themselves, so that seat() can put the model exactly on a
// measurement (d_m = d, v_m = v-hat: tracking error 0 at engage). G and H are O(omega T) numbers
// stored to full relative precision and no step forms 1 + tiny, so the 1.2 Hz poles are as accurate
// in float as the filters' are (a direct form would misplace them: filters.hpp's header comment).
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>

#include "filters.hpp"
#include "skyhook_target.hpp"
#include "status.hpp"
#include "types.hpp"
#include "validation.hpp"

namespace skyreach {

template <typename Scalar, int N>
class SkyhookReferenceModel {
 public:
  using Vec = Vector<Scalar, N>;

  SkyhookReferenceModel() {
    if constexpr (N != Dynamic) resize(N);
  }

  bool resize(Eigen::Index n) {
    if (!fit_size(coeff_, n, kCoefficients) || !fit_size(d_m_, n, 1) || !fit_size(v_m_, n, 1) ||
        !fit_size(v0_prev_, n, 1))
      return false;
    coeff_.setZero();
    reset_zero();
    return true;
  }

  Eigen::Index channels() const { return d_m_.size(); }

  // Channel i follows target t at the sample rate; the target is validated by the caller
  // (controller), the coefficients here: finite, and nonzero ones normal, in Scalar (`field` names
  // the target).
  ConfigStatus configure_channel(Eigen::Index i, const SkyhookTarget& t, double sample_rate_hz,
                                 const char* field = "target_frequency_hz") {
    const double T = 1.0 / sample_rate_hz;
    Eigen::Matrix2d A;
    A << 0.0, 1.0, -t.kbar(), -t.cbar();
    const Eigen::Vector2d B(-1.0, 0.0);
    // I - A T/2 = [[1, -T/2], [K-bar T/2, 1 + C-bar T/2]]: determinant > 1, no cancellation.
    const Eigen::Matrix2d Minv = (Eigen::Matrix2d::Identity() - A * (T / 2.0)).inverse();
    const Eigen::Matrix2d G = Minv * A * T;
    const Eigen::Vector2d H = Minv * B * (T / 2.0);
    const double c[kCoefficients] = {G(0, 0), G(0, 1), G(1, 0), G(1, 1), H(0), H(1), t.kbar(), t.cbar()};
    static const char* const what[kCoefficients] = {"reference-model coefficient G(0, 0)",
                                                    "reference-model coefficient G(0, 1)",
                                                    "reference-model coefficient G(1, 0)",
                                                    "reference-model coefficient G(1, 1)",
                                                    "reference-model coefficient H(0)",
                                                    "reference-model coefficient H(1)",
                                                    "K-bar = omega_s^2",
                                                    "C-bar = 2 zeta_s omega_s"};
    for (int k = 0; k < kCoefficients; ++k) {
      ConfigStatus s = check_in_precision<Scalar>(field, c[k], what[k], true);
      if (!s) return s;
    }
    for (int k = 0; k < kCoefficients; ++k) coeff_(i, k) = static_cast<Scalar>(c[k]);
    return ConfigStatus::success();
  }

  // Advances every channel to the current sample with the base velocity v0m[k]; states pass
  // flush_tiny() (no subnormals from a quiet base).
  template <typename V0>
  void step(const Eigen::MatrixBase<V0>& v0) noexcept {
    const Scalar tiny = flush_offset<Scalar>();
    for (Eigen::Index i = 0; i < d_m_.size(); ++i) {
      const Scalar drive = v0_prev_(i) + v0(i);
      const Scalar d = d_m_(i), v = v_m_(i);
      d_m_(i) = flush_tiny(d + (coeff_(i, 0) * d + coeff_(i, 1) * v + coeff_(i, 4) * drive), tiny);
      v_m_(i) = flush_tiny(v + (coeff_(i, 2) * d + coeff_(i, 3) * v + coeff_(i, 5) * drive), tiny);
      v0_prev_(i) = v0(i);
    }
  }

  // After a numeric fault: on the measurement (d_m = d, v_m = v) with v0 the previous base velocity.
  template <typename D, typename V, typename V0>
  void restore(const Eigen::MatrixBase<D>& d, const Eigen::MatrixBase<V>& v, const Eigen::MatrixBase<V0>& v0) noexcept {
    seat(d, v);
    v0_prev_ = v0;
  }

  // Sum of |d_m| + |v_m|: NaN, Inf or huge if any state is (fixed cost).
  Scalar state_magnitude() const noexcept { return d_m_.cwiseAbs().sum() + v_m_.cwiseAbs().sum(); }

  // Puts the model on the measurement: d_m = d, v_m = v (exactly).
  template <typename D, typename V>
  void seat(const Eigen::MatrixBase<D>& d, const Eigen::MatrixBase<V>& v) noexcept {
    for (Eigen::Index i = 0; i < d_m_.size(); ++i) {
      d_m_(i) = d(i);
      v_m_(i) = v(i);
    }
  }

  // v_m' = -C-bar v_m - K-bar d_m at the current sample (the model's absolute acceleration).
  template <typename Out>
  void acceleration(Eigen::MatrixBase<Out> const& out) const noexcept {
    auto& o = const_cast<Eigen::MatrixBase<Out>&>(out);
    for (Eigen::Index i = 0; i < d_m_.size(); ++i) o(i) = -coeff_(i, 7) * v_m_(i) - coeff_(i, 6) * d_m_(i);
  }

  // Everything to rest (d_m = v_m = 0 and no previous input).
  void reset_zero() noexcept {
    d_m_.setZero();
    v_m_.setZero();
    v0_prev_.setZero();
  }

  const Vec& displacement() const { return d_m_; }  // d_m = x_m - x0
  const Vec& velocity() const { return v_m_; }      // v_m = x_m'

  // Every state (snapshots, snapshot.hpp); the coefficients are configuration.
  template <class V>
  void visit_state(V&& v) {
    v(d_m_);
    v(v_m_);
    v(v0_prev_);
  }

 private:
  static constexpr int kCoefficients = 8;  // G (row-major), H, K-bar, C-bar
  Matrix<Scalar, N, kCoefficients> coeff_;
  Vec d_m_, v_m_, v0_prev_;
};

}  // namespace skyreach
