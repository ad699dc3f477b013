// Gradient adaptation law of eq. (12): a-hat' = -P Y^T sigma, which with the control law (10) makes
// V' = -sigma^T k_d sigma (eq. 13). Discretised by forward Euler at the control rate:
//   a-hat[k+1] = a-hat[k] - T P Y^T sigma[k].
// P is symmetric positive definite; a diagonal P (the paper's diag(1e14, 1e10, 3e8, 1e3)) takes an
// O(p) path, a full P an O(p^2) one.
//
// Robust options (issue 10; all off by default, and then the update is exactly the one above):
//   leakage     a-hat[k+1] -= lambda (a-hat[k] - a0), lambda = 1 - exp(-T rate) (sigma-modification)
//               or 1 - exp(-T rate |sigma|) (e-modification): with Y = 0, a-hat - a0 decays as
//               exp(-rate t) (exp(-rate integral |sigma| dt)), exactly, at any sample rate.
//   projection  the smooth projection operator of Lavretsky & Wise on the step: with the convex
//               f(a) = ((1 + eps) q(a) - 1) / eps, q = |a - a0|^2_W (ellipsoid, W = diag(1/r^2)) or
//               one q_i = ((a_i - c_i)/h_i)^2 per parameter (box, centre c, half-width h), the step is
//               unchanged where f <= 0 (the inner set q <= 1/(1 + eps)) or where it points inward;
//               in the boundary layer its outward part is scaled by 1 - f, which is 0 on the outer
//               set q = 1 (the set configured). That makes q = 1 invariant in continuous time only;
//               the discrete step can still overshoot it, so an overshoot is pulled back onto the
//               set (box: clamp; ellipsoid: radial scaling towards a0), and if rounding leaves that
//               outside too, a-hat is held. a-hat therefore never leaves the configured set.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>

#include <Eigen/Core>

#include "status.hpp"
#include "types.hpp"
#include "validation.hpp"

namespace skyreach {

// Parameter projection of the robust law (ControllerConfig::projection).
enum class Projection : std::uint8_t {
  None = 0,       // the paper's law
  Box = 1,        // per parameter: projection_min <= a-hat <= projection_max
  Ellipsoid = 2,  // sum ((a-hat_i - a0_i) / projection_radius_i)^2 <= 1 (a ball: equal radii)
};
// Leakage of the robust law toward a0 = nominal_estimates (ControllerConfig::leakage).
enum class Leakage : std::uint8_t {
  None = 0,   // the paper's law
  Sigma = 1,  // sigma-modification: -rate (a-hat - a0), rate in 1/s
  E = 2,      // e-modification: -rate |sigma-hat| (a-hat - a0), rate in 1/m (|sigma-hat| in m/s)
};

inline const char* to_string(Projection p) {
  switch (p) {
    case Projection::None: return "none";
    case Projection::Box: return "box";
    case Projection::Ellipsoid: return "ellipsoid";
  }
  return "unknown";
}
inline const char* to_string(Leakage l) {
  switch (l) {
    case Leakage::None: return "none";
    case Leakage::Sigma: return "sigma";
    case Leakage::E: return "e";
  }
  return "unknown";
}

// The robust options as configured (design precision); field names are ControllerConfig's.
template <int P>
struct RobustAdaptationConfig {
  Projection projection = Projection::None;
  const Vector<double, P>* projection_min = nullptr;
  const Vector<double, P>* projection_max = nullptr;
  const Vector<double, P>* projection_radius = nullptr;
  double projection_tolerance = 0.1;
  const Vector<double, P>* nominal_estimates = nullptr;
  Leakage leakage = Leakage::None;
  double leakage_rate = 0.0;
};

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
        !fit_size(step_gain_, p, p) || !fit_size(next_, p, 1) || !fit_size(lo_, p, 1) || !fit_size(hi_, p, 1) ||
        !fit_size(centre_, p, 1) || !fit_size(weight_, p, 1) || !fit_size(nominal_, p, 1) ||
        !fit_size(direction_, p, 1))
      return false;
    estimates_.setZero();
    initial_.setZero();
    next_.setZero();
    lo_.setZero();
    hi_.setZero();
    centre_.setZero();
    weight_.setZero();
    nominal_.setZero();
    direction_.setZero();
    projection_ = Projection::None;
    leakage_ = Leakage::None;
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
    projection_ = Projection::None;
    leakage_ = Leakage::None;
    return ConfigStatus::success();
  }

  // The robust options, after configure(): validated, stored in Scalar. a-hat(0) must lie in the
  // projection set (the projection keeps a-hat where it starts).
  ConfigStatus configure_robust(const RobustAdaptationConfig<P>& r, double sample_rate_hz) {
    projection_ = Projection::None;
    leakage_ = Leakage::None;
    const Eigen::Index p = estimates_.size();
    if (r.projection != Projection::None && r.projection != Projection::Box && r.projection != Projection::Ellipsoid)
      return ConfigStatus::error(ConfigCode::InvalidOption, "projection", "must be None, Box or Ellipsoid");
    if (r.leakage != Leakage::None && r.leakage != Leakage::Sigma && r.leakage != Leakage::E)
      return ConfigStatus::error(ConfigCode::InvalidOption, "leakage", "must be None, Sigma or E");
    const bool need_nominal = r.projection == Projection::Ellipsoid || r.leakage != Leakage::None;
    ConfigStatus s;
    if (need_nominal) {
      s = check_shape("nominal_estimates", *r.nominal_estimates, p, 1);
      if (s) s = check_finite("nominal_estimates", *r.nominal_estimates);
      if (s) s = check_all_in_precision<Scalar>("nominal_estimates", *r.nominal_estimates, "a0", false);
      if (!s)
        return with_message_suffix(
            s, r.projection == Projection::Ellipsoid ? " (the ellipsoid's centre a0)" : " (the leakage target a0)");
      nominal_ = r.nominal_estimates->template cast<Scalar>();
    }
    if (r.projection != Projection::None) {
      if (!(r.projection_tolerance > 0.0) || !finite(r.projection_tolerance))
        return ConfigStatus::error(finite(r.projection_tolerance) ? ConfigCode::NotPositive : ConfigCode::NotFinite,
                                   "projection_tolerance",
                                   "the boundary layer eps of the projection must be a finite number > 0, got %g; "
                                   "0.1 scales the step down over the outer 5%% of the set's radius",
                                   r.projection_tolerance);
      s = check_in_precision<Scalar>("projection_tolerance", 1.0 / r.projection_tolerance, "1/eps", true);
      if (!s) return s;
      inv_eps_ = static_cast<Scalar>(1.0 / r.projection_tolerance);
      one_plus_eps_ = static_cast<Scalar>(1.0 + r.projection_tolerance);
    }
    if (r.projection == Projection::Box) {
      s = configure_box(*r.projection_min, *r.projection_max);
      if (!s) return s;
    } else if (r.projection == Projection::Ellipsoid) {
      s = configure_ellipsoid(*r.projection_radius);
      if (!s) return s;
    }
    if (!finite(r.leakage_rate) || r.leakage_rate < 0.0)
      return ConfigStatus::error(finite(r.leakage_rate) ? ConfigCode::InvalidRange : ConfigCode::NotFinite,
                                 "leakage_rate", "must be a finite number >= 0 (1/s for sigma, 1/m for e), got %g",
                                 r.leakage_rate);
    if (r.leakage != Leakage::None) {
      if (!(r.leakage_rate > 0.0))
        return ConfigStatus::error(ConfigCode::NotPositive, "leakage_rate",
                                   "leakage %s needs a rate > 0 (%s), got 0; or switch leakage off (none)",
                                   to_string(r.leakage), r.leakage == Leakage::Sigma ? "1/s" : "1/m");
      const double T = 1.0 / sample_rate_hz;
      if (r.leakage == Leakage::Sigma) {
        const double lambda = -std::expm1(-T * r.leakage_rate);
        s = check_in_precision<Scalar>("leakage_rate", lambda, "the decay per sample 1 - exp(-rate/sample_rate_hz)",
                                       true);
        if (!s) return s;
        leak_ = static_cast<Scalar>(lambda);
      } else {
        s = check_in_precision<Scalar>("leakage_rate", T * r.leakage_rate, "rate/sample_rate_hz", true);
        if (!s) return s;
        leak_ = static_cast<Scalar>(T * r.leakage_rate);
      }
    }
    projection_ = r.projection;
    leakage_ = r.leakage;
    return ConfigStatus::success();
  }

  // Applies one step given grad = Y^T sigma. Returns false (and leaves a-hat untouched) if the new
  // a-hat would not be finite or the sum of its magnitudes would come within 2^10 of overflow:
  // a-hat is always finite.
  // sigma_norm = |sigma-hat| (m/s), read by e-modification only.
  template <typename Grad>
  bool update(const Eigen::MatrixBase<Grad>& grad, Scalar sigma_norm = Scalar(0)) noexcept {
    if (diagonal_)
      next_ = estimates_ - step_gain_diag_.cwiseProduct(grad);
    else
      next_.noalias() = estimates_ - step_gain_ * grad;
    if (leakage_ != Leakage::None) leak(sigma_norm);
    // One comparison for all p: the sum of |a-hat| is NaN or Inf if any entry is (false for NaN).
    if (!(magnitude_sum(next_) <= overflow_threshold<Scalar>())) return false;
    if (projection_ == Projection::Box)
      project_box();
    else if (projection_ == Projection::Ellipsoid && !project_ellipsoid())
      return true;  // rounding left the pulled-back step outside: a-hat held (inside)
    estimates_ = next_;
    return true;
  }

  // q(a) of the ellipsoid (1 on its surface), in Scalar as update() evaluates it.
  template <typename A>
  Scalar ellipsoid_level(const Eigen::MatrixBase<A>& a) const noexcept {
    Scalar q(0);
    for (Eigen::Index i = 0; i < a.size(); ++i) {
      const Scalar e = (a(i) - nominal_(i)) * weight_(i);
      q += e * e;
    }
    return q;
  }

  void reset() noexcept { estimates_ = initial_; }
  // Zeroes the scratch of a refused update (it may hold the non-finite values that were refused).
  void clear_scratch() noexcept { next_.setZero(); }

  // a-hat. There is no writable reference to it: a warm start goes through set_estimates(), which
  // keeps a-hat finite and inside the projection set.
  const ParamVec& estimates() const { return estimates_; }

  // Sets a-hat from outside (a warm start, e.g. from saved estimates), after configure() and
  // configure_robust(): p entries (field "estimates"), each finite and, in Scalar, not within 2^10
  // of overflow (as a-hat(0)), and with a projection inside its set as stored in Scalar (the box,
  // or q <= 1 for the ellipsoid), where the projection keeps a-hat. On an error a-hat is unchanged.
  // No allocation (next_ is the scratch), so a restart may call it from the real-time task.
  template <typename A>
  ConfigStatus set_estimates(const Eigen::MatrixBase<A>& a) noexcept {
    const Eigen::Index p = estimates_.size();
    if (a.size() != p || (a.rows() != 1 && a.cols() != 1))
      return ConfigStatus::error(ConfigCode::SizeMismatch, "estimates",
                                 "need a vector of %d parameters (the controller's layout), got shape (%d, %d)",
                                 static_cast<int>(p), static_cast<int>(a.rows()), static_cast<int>(a.cols()));
    for (Eigen::Index i = 0; i < p; ++i) {
      const double x = static_cast<double>(a.derived().coeff(i));
      if (!std::isfinite(x))
        return ConfigStatus::error(ConfigCode::NotFinite, "estimates", "parameter %d is %g; every entry must be finite",
                                   static_cast<int>(i), x);
      const Scalar v = static_cast<Scalar>(x);
      if (!(std::abs(v) <= overflow_threshold<Scalar>()))
        return ConfigStatus::error(ConfigCode::InvalidRange, "estimates",
                                   "parameter %d = %g is beyond 2^-10 of the largest finite %s (%g): the controller "
                                   "would treat it as an overflow",
                                   static_cast<int>(i), x, scalar_name<Scalar>(),
                                   static_cast<double>(std::numeric_limits<Scalar>::max()));
      next_(i) = v;
    }
    if (projection_ == Projection::Box) {
      for (Eigen::Index i = 0; i < p; ++i)
        if (!(next_(i) >= lo_(i) && next_(i) <= hi_(i)))
          return ConfigStatus::error(ConfigCode::InvalidRange, "estimates",
                                     "parameter %d = %g is outside the projection box [%g, %g] (projection_min, "
                                     "projection_max); the projection keeps a-hat inside it, so a warm start must "
                                     "start there",
                                     static_cast<int>(i), static_cast<double>(next_(i)), static_cast<double>(lo_(i)),
                                     static_cast<double>(hi_(i)));
    } else if (projection_ == Projection::Ellipsoid) {
      const Scalar q = ellipsoid_level(next_);
      if (!(q <= Scalar(1)))
        return ConfigStatus::error(ConfigCode::InvalidRange, "estimates",
                                   "the estimates are outside the projection ellipsoid around nominal_estimates "
                                   "(|a - a0|_W^2 = %g > 1, projection_radius); the projection keeps a-hat inside "
                                   "it, so a warm start must start there",
                                   static_cast<double>(q));
    }
    estimates_ = next_;
    next_.setZero();  // scratch as configure() leaves it
    return ConfigStatus::success();
  }

  // Every state (snapshots, snapshot.hpp): a-hat. next_ and direction_ are scratch that update()
  // rewrites before reading; the rest is configuration.
  template <class V>
  void visit_state(V&& v) {
    v(estimates_);
  }
  const ParamVec& initial_estimates() const { return initial_; }
  bool diagonal_gain() const { return diagonal_; }
  Projection projection() const { return projection_; }
  Leakage leakage() const { return leakage_; }
  // The box as stored (Scalar, rounded inward), the ellipsoid's weights 1/r and a0.
  const ParamVec& box_min() const { return lo_; }
  const ParamVec& box_max() const { return hi_; }
  const ParamVec& ellipsoid_weights() const { return weight_; }
  const ParamVec& nominal_estimates() const { return nominal_; }

 private:
  static ConfigStatus with_message_suffix(ConfigStatus s, const char* suffix) {
    const std::size_t len = std::strlen(s.message);
    std::snprintf(s.message + len, sizeof s.message - len, "%s", suffix);
    return s;
  }

  // Nearest Scalar at or inside the bound (a float box must not be wider than the double one).
  static Scalar inward(double bound, bool lower) {
    Scalar v = static_cast<Scalar>(bound);
    if (lower && static_cast<double>(v) < bound) v = std::nextafter(v, std::numeric_limits<Scalar>::infinity());
    if (!lower && static_cast<double>(v) > bound) v = std::nextafter(v, -std::numeric_limits<Scalar>::infinity());
    return v;
  }

  ConfigStatus configure_box(const Vector<double, P>& lo, const Vector<double, P>& hi) {
    const Eigen::Index p = estimates_.size();
    const struct {
      const char* name;
      const Vector<double, P>& v;
    } bounds[2] = {{"projection_min", lo}, {"projection_max", hi}};
    for (const auto& b : bounds)
      if (b.v.size() != p)
        return ConfigStatus::error(ConfigCode::SizeMismatch, b.name,
                                   "projection box needs %s with one bound per parameter (%d), got %d", b.name,
                                   static_cast<int>(p), static_cast<int>(b.v.size()));
    ConfigStatus s = check_finite("projection_min", lo);
    if (s) s = check_finite("projection_max", hi);
    if (s) s = check_all_in_precision<Scalar>("projection_min", lo, "projection_min", false);
    if (s) s = check_all_in_precision<Scalar>("projection_max", hi, "projection_max", false);
    if (!s) return s;
    for (Eigen::Index i = 0; i < p; ++i) {
      lo_(i) = inward(lo(i), true);
      hi_(i) = inward(hi(i), false);
      centre_(i) = static_cast<Scalar>(0.5 * lo(i) + 0.5 * hi(i));
      const double half = 0.5 * hi(i) - 0.5 * lo(i);
      if (!(lo_(i) < hi_(i)) || !(static_cast<Scalar>(1.0 / half) >= std::numeric_limits<Scalar>::min()))
        return ConfigStatus::error(ConfigCode::InvalidRange, "projection_max",
                                   "parameter %d: projection_max (%g) must exceed projection_min (%g) by a range "
                                   "the controller's %s can hold",
                                   static_cast<int>(i), hi(i), lo(i), scalar_name<Scalar>());
      weight_(i) = static_cast<Scalar>(1.0 / half);
      if (!(initial_(i) >= lo_(i) && initial_(i) <= hi_(i)))
        return ConfigStatus::error(ConfigCode::InvalidRange, initial_(i) < lo_(i) ? "projection_min" : "projection_max",
                                   "parameter %d: a-hat(0) = %g is outside [%g, %g]; the projection keeps a-hat in "
                                   "the box it starts in: widen the box or change initial_estimates",
                                   static_cast<int>(i), static_cast<double>(initial_(i)), lo(i), hi(i));
    }
    return ConfigStatus::success();
  }

  ConfigStatus configure_ellipsoid(const Vector<double, P>& radius) {
    const Eigen::Index p = estimates_.size();
    if (radius.size() != p)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "projection_radius",
                                 "projection ellipsoid needs one semi-axis per parameter (%d), got %d",
                                 static_cast<int>(p), static_cast<int>(radius.size()));
    ConfigStatus s = check_positive_entries("projection_radius", radius, "semi-axis");
    if (!s) return s;
    for (Eigen::Index i = 0; i < p; ++i) {
      s = check_in_precision<Scalar>("projection_radius", 1.0 / radius(i), "1/semi-axis", true);
      if (!s) return s;
      weight_(i) = static_cast<Scalar>(1.0 / radius(i));
    }
    const Scalar q0 = ellipsoid_level(initial_);
    if (!(q0 <= Scalar(1)))
      return ConfigStatus::error(ConfigCode::InvalidRange, "projection_radius",
                                 "a-hat(0) is outside the ellipsoid around nominal_estimates (|a-hat(0) - a0|_W^2 = "
                                 "%g > 1); the projection keeps a-hat in the set it starts in: enlarge the radii, "
                                 "or move nominal_estimates or initial_estimates",
                                 static_cast<double>(q0));
    return ConfigStatus::success();
  }

  // next -= lambda (a-hat - a0), lambda = 1 - exp(-T rate) or 1 - exp(-T rate |sigma|).
  void leak(Scalar sigma_norm) noexcept {
    const Scalar lambda = leakage_ == Leakage::Sigma ? leak_ : -std::expm1(-leak_ * sigma_norm);
    for (Eigen::Index i = 0; i < next_.size(); ++i) next_(i) -= lambda * (estimates_(i) - nominal_(i));
  }

  // Per parameter: the outward part of the step scaled by 1 - f_i in the boundary layer, then the
  // hard clamp (exact in floating point) for a discrete overshoot.
  void project_box() noexcept {
    for (Eigen::Index i = 0; i < next_.size(); ++i) {
      const Scalar a = estimates_(i), e = (a - centre_(i)) * weight_(i);
      const Scalar f = (one_plus_eps_ * e * e - Scalar(1)) * inv_eps_;
      const Scalar step = next_(i) - a;
      if (f > Scalar(0) && step * e > Scalar(0)) next_(i) = a + step * std::max(Scalar(1) - f, Scalar(0));
      next_(i) = std::min(std::max(next_(i), lo_(i)), hi_(i));
    }
  }

  // Lavretsky & Wise with the gain: step -= f (Gamma g)(g^T step)/(g^T Gamma g), g = W^2 (a - a0)
  // (the gradient of f up to a positive factor), Gamma = T P, when f > 0 and g^T step > 0. Then an
  // overshoot of q = 1 is scaled back onto it. False if a-hat must be held.
  bool project_ellipsoid() noexcept {
    const Eigen::Index p = next_.size();
    const Scalar q = ellipsoid_level(estimates_);
    const Scalar f = (one_plus_eps_ * q - Scalar(1)) * inv_eps_;
    if (f > Scalar(0)) {
      Scalar g_step(0);
      for (Eigen::Index i = 0; i < p; ++i) {
        direction_(i) = (estimates_(i) - nominal_(i)) * weight_(i) * weight_(i);  // g
        g_step += direction_(i) * (next_(i) - estimates_(i));
      }
      if (g_step > Scalar(0)) {
        // direction_ <- Gamma g (in place for a diagonal gain; a full one needs g intact while it
        // multiplies, so lo_, unused by an ellipsoid, holds the product).
        Scalar g_gamma_g(0);
        if (diagonal_) {
          for (Eigen::Index i = 0; i < p; ++i) {
            const Scalar gg = step_gain_diag_(i) * direction_(i);
            g_gamma_g += direction_(i) * gg;
            direction_(i) = gg;
          }
        } else {
          for (Eigen::Index i = 0; i < p; ++i) {
            Scalar gg(0);
            for (Eigen::Index j = 0; j < p; ++j) gg += step_gain_(i, j) * direction_(j);
            g_gamma_g += direction_(i) * gg;
            lo_(i) = gg;  // lo_/hi_ are unused by an ellipsoid: scratch
          }
          direction_ = lo_;
        }
        if (g_gamma_g > Scalar(0)) {
          const Scalar k = std::min(f, Scalar(1)) * g_step / g_gamma_g;
          if (std::isfinite(k))
            for (Eigen::Index i = 0; i < p; ++i) next_(i) -= k * direction_(i);
        }
      }
    }
    const Scalar q_next = ellipsoid_level(next_);
    if (q_next <= Scalar(1)) return true;
    if (!std::isfinite(q_next)) return false;
    const Scalar scale = Scalar(1) / std::sqrt(q_next);
    for (Eigen::Index i = 0; i < p; ++i) next_(i) = nominal_(i) + (next_(i) - nominal_(i)) * scale;
    return ellipsoid_level(next_) <= Scalar(1);
  }

  ParamVec estimates_, initial_, step_gain_diag_, next_;
  GainMat step_gain_;
  bool diagonal_ = true;
  // Robust options (see the top of this file).
  ParamVec lo_, hi_, centre_, weight_, nominal_, direction_;
  Scalar inv_eps_ = Scalar(10), one_plus_eps_ = Scalar(1.1), leak_ = Scalar(0);
  Projection projection_ = Projection::None;
  Leakage leakage_ = Leakage::None;
};

}  // namespace skyreach
