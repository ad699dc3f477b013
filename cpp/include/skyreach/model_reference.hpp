// The model-reference adaptive controller (MRAC) the paper argues against (its refs [14]-[16]): the
// plant tracks a skyhook reference model driven by a *measured base velocity*, with the same
// Lyapunov (Slotine-Li [19]) adaptation of the same parameters. A baseline beside the model-reaching
// Controller (controller.hpp), with the same real-time rules.
//
// Per sample, from the gap sensor d = x - x0, the raw geophone and the base velocity sensor v0m:
//   v-hat, d'        as the model-reaching controller (adaptive_law.hpp)
//   d_m, v_m        <- reference model d_m' = v_m - v0m, v_m' = -C-bar v_m - K-bar d_m   eq. (2), reference_model.hpp
//   e  = d - d_m,  e' = v-hat - v_m                        tracking error (e = x - x_m)
//   s  = e' + Lambda e                                     composite error, Lambda = diag(2 pi tracking_bandwidth_hz)
//   x_r'' = v_m' - Lambda e'                               reference acceleration
//   Y  = [d, d', x_r'', sgn(d')]                           the same Regressor, mass signal x_r''
//   u  = B+ (Y a-hat - k_d s)                              eq. (10) with s for sigma
//   a-hat <- a-hat - T P Y^T s                             eq. (12) with s for sigma
//
// Why it is the same law: with x_r' = v_m - Lambda e, s = x' - x_r' and M s' = B u - Y a for
// Y a = K d + C d' + M x_r'' + F sgn(d'), so V = s^T M s / 2 + a~^T P^-1 a~ / 2 gives V' = -s^T k_d s.
// On engage the model is seated on the measurement (d_m = d, v_m = v-hat), so e = s = 0 exactly at
// that sample.
//
// The geophone condition is not eq. (17): on s = 0 the tracking error obeys (G(s) s + Lambda) e = 0
// with the corrected geophone G = s^2/(s^2 + 2 zeta_g omega_g s + omega_g^2), i.e.
// s^3 + Lambda (s^2 + 2 zeta_g omega_g s + omega_g^2) = 0, Hurwitz iff Lambda > omega_g / (2 zeta_g)
// (Routh). The skyhook target does not enter: it is in the reference model, outside the loop. With
// the plant on s = 0, x/x0 = H (s + Lambda)/(G s + Lambda), H the skyhook's transmissibility.
//
// configure() validates everything and is the only place that may allocate (Dynamic sizes only).
// step() is noexcept, allocation-free, lock-free, does no I/O and has a fixed cost.
#pragma once

#include <Eigen/Core>

#include "adaptive_law.hpp"
#include "config.hpp"
#include "controller_base.hpp"
#include "compiled_laws.hpp"
#include "filters.hpp"
#include "reference_model.hpp"
#include "regressor.hpp"
#include "skyhook_target.hpp"
#include "snapshot.hpp"
#include "status.hpp"
#include "types.hpp"
#include "validation.hpp"

namespace skyreach {

// Highest tracking bandwidth, as a fraction of the sample rate: at the corner Lambda a sample of
// computation delay costs Lambda T = 2 pi f/fs rad of phase, 0.31 rad (18 degrees) at fs/20.
inline constexpr double max_tracking_fraction_of_sample_rate = 0.05;

// The model-reference loop's geophone condition (see the header comment), in the shape of eq. (17):
// ratio = Lambda/omega_g must exceed bound = 1/(2 zeta_g).
inline GeophoneStability tracking_stability(double lambda, double omega_g, double zeta_g) {
  return {lambda / omega_g, 1.0 / (2.0 * zeta_g)};
}

template <int NDof, int NAct, int NPar>
struct ModelReferenceConfig {
  // Every shared setting: rate, target (here: the reference model), geophone and its correction,
  // relative-velocity estimator, regressor layout, k_d, B, P, a-hat(0), adaptation, range, faults.
  // allow_unstable_geophone opts out of this law's geophone condition (not eq. 17).
  ControllerConfig<NDof, NAct, NPar> law;
  // Lambda / (2 pi) per DOF (Hz): the corner of the tracking error's dynamics s = e' + Lambda e = 0.
  Vector<double, NDof> tracking_bandwidth_hz;

  // Default Lambda / (2 pi): 10 Hz is 8x the reference model's 1.2 Hz poles and 20x the corrected
  // geophone's 0.5 Hz corner (condition Lambda > omega_g/(2 zeta_g), i.e. > 0.36 Hz: margin 28), so
  // on s = 0 x/x0 stays within 0.63 dB of the ideal skyhook at every frequency (0.32 dB at 10 Hz;
  // 1.3 dB with 5 Hz); and 48x below the s loop's k_d/(2 pi m) = 480 Hz (m = 1 kg), so the two
  // loops stay separated. Higher buys little and multiplies the gap-sensor noise fed to the
  // actuator, k_d Lambda per metre.
  static constexpr double paper_tracking_bandwidth_hz = 10.0;

  // law = ControllerConfig::paper(n, layout); tracking_bandwidth_hz = 10 Hz per DOF.
  static ModelReferenceConfig paper(Eigen::Index n = NDof == Dynamic ? 1 : NDof, const RegressorLayout& layout = {}) {
    ModelReferenceConfig c;
    c.law = ControllerConfig<NDof, NAct, NPar>::paper(n, layout);
    fit_size(c.tracking_bandwidth_hz, n, 1);
    c.tracking_bandwidth_hz.setConstant(paper_tracking_bandwidth_hz);
    return c;
  }
};

template <typename Scalar, int NDof, int NAct, int NPar>
class ModelReferenceController : public AdaptiveControllerBase<Scalar, NDof, NAct, NPar> {
  using Base = AdaptiveControllerBase<Scalar, NDof, NAct, NPar>;
  using typename Base::Law;
  using Base::law_;

 public:
  using Config = ModelReferenceConfig<NDof, NAct, NPar>;
  using typename Base::ActVec;
  using typename Base::DofVec;
  using typename Base::ParamVec;

  ModelReferenceController() = default;

  // Validates the configuration and builds every component; errors in `law` name "law.<field>".
  // On failure the controller is unconfigured and step() returns NotConfigured with a zero output.
  // (Defined below the class: see Controller::configure.)
  ConfigStatus configure(const Config& cfg);

  // engage() (from the base) seats the reference model on the measurement: e = s = 0 at the next
  // sample.

  // Filters and reference model to rest, a-hat to a-hat(0), disengaged.
  void reset() noexcept {
    law_.reset();
    reference_.reset_zero();
    v0_in_.setZero();
    e_.setZero();
    e_rate_.setZero();
    s_.setZero();
    reference_acceleration_.setZero();
  }

  // One control sample. relative_displacement: gap sensor d = x - x0 (m); geophone: raw geophone
  // reading (m/s); base_velocity: the measured base velocity v0m (m/s) that drives the reference.
  // An entry of any of the three outside its plausible range (law.max_relative_displacement,
  // max_geophone_velocity, max_base_velocity; NaN and Inf included) is an InputFault (states held,
  // safe output). A state or output that overflows is a NumericFault: safe output, the filters and
  // the reference model restored on this sample (s = 0), and the controller goes on by itself.
  template <typename D, typename G, typename V>
  StepStatus step(const Eigen::MatrixBase<D>& relative_displacement, const Eigen::MatrixBase<G>& geophone,
                  const Eigen::MatrixBase<V>& base_velocity) noexcept {
    return law_.finish(step_sample(relative_displacement, geophone, base_velocity));
  }

  // ---- results of the last step (the rest: AdaptiveControllerBase) ----
  const DofVec& sigma() const { return s_; }  // composite error s = e' + Lambda e
  const DofVec& reference_displacement() const { return reference_.displacement(); }  // d_m = x_m - x0
  const DofVec& reference_velocity() const { return reference_.velocity(); }          // v_m = x_m'
  const DofVec& reference_acceleration() const { return reference_acceleration_; }    // v_m'
  const DofVec& tracking_error() const { return e_; }                                 // e = d - d_m
  const DofVec& tracking_error_rate() const { return e_rate_; }                       // e' = v-hat - v_m
  // True if every value the controller holds is finite (tests and diagnostics; not for step()).
  bool all_states_finite() const {
    return law_.all_finite() && reference_.displacement().allFinite() && reference_.velocity().allFinite() &&
           reference_acceleration_.allFinite() && e_.allFinite() && e_rate_.allFinite() && s_.allFinite() &&
           v0_in_.allFinite();
  }

  // ---- configuration facts (the rest: AdaptiveControllerBase) ----
  const DofVec& tracking_bandwidth() const { return lambda_; }  // Lambda (rad/s)
  // This law's geophone condition for DOF i, with the geophone the loop actually sees.
  GeophoneStability tracking_stability_of(Eigen::Index i) const { return stability_[static_cast<std::size_t>(i)]; }

  // ---- snapshots (snapshot.hpp; README "Snapshots and warm start"): as Controller's ----
  template <std::size_t Capacity>
  SnapshotStatus snapshot(Snapshot<Scalar, NDof, NAct, NPar, Capacity>& s) const noexcept {
    return snapshot_detail::take<Scalar>(*this, SnapshotLaw::ModelReference, fingerprint_, s);
  }
  template <std::size_t Capacity>
  SnapshotStatus restore(const Snapshot<Scalar, NDof, NAct, NPar, Capacity>& s) noexcept {
    return snapshot_detail::restore<Scalar>(*this, SnapshotLaw::ModelReference, fingerprint_, s);
  }
  // One hash per field: "law.<field>" for the shared settings, then tracking_bandwidth_hz.
  const ConfigFingerprint& config_fingerprint() const { return fingerprint_; }
  // Every state, in a fixed order (the shared law's, then the reference model and the errors).
  // v0_in_ is rewritten by every step() before use.
  template <class V>
  void visit_state(V&& v) {
    this->visit_law_state(v);
    reference_.visit_state(v);
    v(e_);
    v(e_rate_);
    v(s_);
    v(reference_acceleration_);
  }

 private:
  // One sample of step(), before its status is counted.
  template <typename D, typename G, typename V>
  SKYREACH_ALWAYS_INLINE StepStatus step_sample(const Eigen::MatrixBase<D>& relative_displacement,
                                                const Eigen::MatrixBase<G>& geophone,
                                                const Eigen::MatrixBase<V>& base_velocity) noexcept {
    if (!law_.configured()) return law_.not_configured();
    eigen_assert(relative_displacement.size() == law_.dofs() && geophone.size() == law_.dofs() &&
                 base_velocity.size() == law_.dofs());
    const bool v0_ok = Law::take_channel(base_velocity, v0_in_, law_.max_base_velocity());
    // The gap sensor and geophone taken and checked as the other law's; v0 refused is an input fault.
    const StepStatus front = law_.admit(relative_displacement, geophone, v0_ok);
    if (front != StepStatus::Ok) {
      v0_in_.setZero();
      return front;
    }

    const RegressorSignals<Scalar, NDof>& signals = law_.signals();
    const DofVec& v_hat = law_.corrected_velocity();
    reference_.step(v0_in_);
    if (law_.take_seat()) reference_.seat(signals.displacement, v_hat);
    reference_.acceleration(reference_acceleration_);
    const DofVec& d_m = reference_.displacement();
    const DofVec& v_m = reference_.velocity();
    for (Eigen::Index i = 0; i < law_.dofs(); ++i) {
      e_(i) = signals.displacement(i) - d_m(i);
      e_rate_(i) = v_hat(i) - v_m(i);
      s_(i) = e_rate_(i) + lambda_(i) * e_(i);
    }
    return law_.conclude(
        s_, [this]() noexcept { return reference_.state_magnitude(); },
        [this](DofVec& mass_signal) noexcept {
          for (Eigen::Index i = 0; i < law_.dofs(); ++i)
            mass_signal(i) = reference_acceleration_(i) - lambda_(i) * e_rate_(i);  // x_r''
        },
        [this]() noexcept { restore(); });
  }

  // tracking_bandwidth_hz, the geophone condition and the reference model; `law` is already valid.
  ConfigStatus configure_tracking(const Config& c) {
    const Eigen::Index n = law_.dofs();
    ConfigStatus s = check_shape("tracking_bandwidth_hz", c.tracking_bandwidth_hz, n, 1);
    if (!s) return s;
    s = check_positive_entries("tracking_bandwidth_hz", c.tracking_bandwidth_hz, "tracking bandwidth (Hz)");
    if (!s) return s;
    if (!reference_.resize(n) || !fit_size(lambda_, n, 1) || !fit_size(e_, n, 1) || !fit_size(e_rate_, n, 1) ||
        !fit_size(s_, n, 1) || !fit_size(reference_acceleration_, n, 1) || !fit_size(v0_in_, n, 1))
      return ConfigStatus::error(ConfigCode::SizeMismatch, "tracking_bandwidth_hz", "DOF count does not fit");
    const double fs = c.law.sample_rate_hz;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double f = c.tracking_bandwidth_hz(i);
      const double f_max = max_tracking_fraction_of_sample_rate * fs;
      if (f > f_max)
        return ConfigStatus::error(ConfigCode::SampleRateTooLow, "tracking_bandwidth_hz",
                                   "DOF %d: %g Hz is above fs/20 = %g Hz, where a sample of delay costs more than "
                                   "18 degrees of phase at the corner; lower it or raise law.sample_rate_hz to at "
                                   "least %g Hz",
                                   static_cast<int>(i), f, f_max, f / max_tracking_fraction_of_sample_rate);
      const typename Law::GeophoneCorner& g = law_.loop_geophone(i);
      const GeophoneStability st = tracking_stability(2.0 * pi * f, g.omega, g.zeta);
      stability_[static_cast<std::size_t>(i)] = st;
      if (!st.stable() && !c.law.allow_unstable_geophone)
        return ConfigStatus::error(
            ConfigCode::GeophoneUnstable, "tracking_bandwidth_hz",
            "DOF %d: on s = 0 the tracking error obeys s^3 + Lambda (s^2 + 2 zeta_g omega_g s + omega_g^2) = 0, "
            "stable iff Lambda > omega_g/(2 zeta_g); with the %s geophone (%.4g Hz, zeta %.3g) that needs more "
            "than %.4g Hz, got %.4g Hz. Raise tracking_bandwidth_hz, or set law.allow_unstable_geophone = true "
            "to study it",
            static_cast<int>(i), c.law.geophone_correction ? "corrected" : "raw", g.omega / (2.0 * pi), g.zeta,
            g.omega / (2.0 * pi) * st.bound, f);
      s = check_in_precision<Scalar>("tracking_bandwidth_hz", 2.0 * pi * f, "Lambda = 2 pi tracking_bandwidth_hz",
                                     true);
      if (!s) return s;
      lambda_(i) = static_cast<Scalar>(2.0 * pi * f);
      s = reference_.configure_channel(i, law_.target(i), fs, "law.target_frequency_hz");
      if (!s) return s;
    }
    return ConfigStatus::success();
  }

  // After a numeric fault (the law has restored its front end on this sample): the reference model
  // on the measurement, e = e' = s = 0.
  SKYREACH_COLD void restore() noexcept {
    reference_.restore(law_.signals().displacement, law_.corrected_velocity(), v0_in_);
    reference_acceleration_.setZero();  // recomputed by the next step (here it could overflow)
    e_.setZero();
    e_rate_.setZero();
    s_.setZero();
  }

  SkyhookReferenceModel<Scalar, NDof> reference_;
  DofVec lambda_, e_, e_rate_, s_, reference_acceleration_;
  DofVec v0_in_;  // the base-velocity sample in Scalar, as accepted
  GeophoneStability stability_[Law::kMaxDofForStatic]{};
  ConfigFingerprint fingerprint_{};  // of the configuration (snapshots)
};

template <typename Scalar, int NDof, int NAct, int NPar>
ConfigStatus ModelReferenceController<Scalar, NDof, NAct, NPar>::configure(const Config& cfg) {
  ConfigStatus s = with_field_prefix(law_.configure(cfg.law), "law.");
  if (s) s = configure_tracking(cfg);
  fingerprint_ = s ? model_reference_config_fingerprint(cfg) : ConfigFingerprint{};
  law_.set_configured(s.ok());
  if (s) reset();
  return s;
}

// Common instantiations.
using SdofModelReferenceConfig = ModelReferenceConfig<1, 1, 4>;
using SdofModelReferenceController = ModelReferenceController<double, 1, 1, 4>;
using SdofModelReferenceControllerF = ModelReferenceController<float, 1, 1, 4>;
using DynamicModelReferenceConfig = ModelReferenceConfig<Dynamic, Dynamic, Dynamic>;
using DynamicModelReferenceController = ModelReferenceController<double, Dynamic, Dynamic, Dynamic>;

// Compiled in a library where one of these says so (compiled_laws.hpp).
#if defined(SKYREACH_DYNAMIC_LAWS_COMPILED)
SKYREACH_DYNAMIC_LAW_SIZES(SKYREACH_DECLARE_COMPILED, ModelReferenceController)
#endif
#if defined(SKYREACH_FIXED_LAWS_COMPILED)
SKYREACH_SDOF_LAW_SIZES(SKYREACH_DECLARE_COMPILED, ModelReferenceController)
SKYREACH_MDOF_MODEL_REFERENCE_SIZES(SKYREACH_DECLARE_COMPILED)
#endif

}  // namespace skyreach
