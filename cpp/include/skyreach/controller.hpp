// The model-reaching adaptive controller of Zuo, Slotine and Nayfeh, one sample at a time.
//
// Per sample, from the gap sensor d = x - x0 and the raw geophone reading:
//   v-hat   = correction network (geophone)                 section III, eq. (15)-(16)
//   d'      = s/(1 + tau s) d                                 section III (pole at 1.5 kHz)
//   z      <- z + trapezoid(-C-bar z + K-bar d)               eq. (3)/(16), manifold.hpp
//   sigma   = v-hat + z                                       eq. (16)
//   Y       = [d, d', C-bar z - K-bar d, sgn(d')]             eq. (5)/(19), regressor.hpp
//   u       = B+ (Y a-hat - k_d sigma)                        eq. (10)
//   a-hat  <- a-hat - T P Y^T sigma                           eq. (12), adaptation.hpp
//
// The front end, the law and the fault handling are shared with the model-reference controller
// (adaptive_law.hpp); what is this controller's own is the manifold and eq. (17).
//
// configure() validates everything and is the only place that may allocate (Dynamic sizes only).
// step() is noexcept, allocation-free, lock-free, does no I/O and has a fixed cost: it is what a
// real-time task calls.
#pragma once

#include <Eigen/Core>

#include "adaptive_law.hpp"
#include "config.hpp"
#include "controller_base.hpp"
#include "compiled_laws.hpp"
#include "filters.hpp"
#include "manifold.hpp"
#include "regressor.hpp"
#include "skyhook_target.hpp"
#include "snapshot.hpp"
#include "status.hpp"
#include "types.hpp"

namespace skyreach {

template <typename Scalar, int NDof, int NAct, int NPar>
class Controller : public AdaptiveControllerBase<Scalar, NDof, NAct, NPar> {
  using Base = AdaptiveControllerBase<Scalar, NDof, NAct, NPar>;
  using typename Base::Law;
  using Base::law_;

 public:
  using Config = ControllerConfig<NDof, NAct, NPar>;
  using typename Base::ActVec;
  using typename Base::DofVec;
  using typename Base::ParamVec;

  Controller() = default;

  // Validates the configuration and builds every component. On failure the controller stays (or
  // becomes) unconfigured and step() returns NotConfigured with a zero output.
  // (Defined below the class, not inline: where compiled_laws.hpp's macros say that a library
  // holds the common instantiations, a translation unit then compiles none of the design code.)
  ConfigStatus configure(const Config& cfg);

  // engage() (from the base) seats the manifold so that sigma = 0 exactly at the next sample.

  // Filters and manifold to rest, a-hat to a-hat(0), disengaged.
  void reset() noexcept {
    law_.reset();
    manifold_.reset_zero();
    sigma_.setZero();
  }

  // One control sample. relative_displacement: gap sensor d = x - x0 (m); geophone: raw geophone
  // velocity reading (m/s). Writes output() (r actuator commands) and returns what happened. A
  // sample outside max_relative_displacement / max_geophone_velocity (NaN and Inf included) is an
  // InputFault: states held, safe output. A state or output that overflows is a NumericFault: safe
  // output, and the filters and manifold are restored on this sample (sigma = 0), so the controller
  // goes on by itself from the next one.
  // A sample the sensor-fault detectors refuse (clipped, frozen, spike, disconnected geophone:
  // sensor_faults.hpp) is handled as an input fault with its own status. Every sample's status is
  // counted in counters().
  template <typename D, typename G>
  StepStatus step(const Eigen::MatrixBase<D>& relative_displacement, const Eigen::MatrixBase<G>& geophone) noexcept {
    return law_.finish(step_sample(relative_displacement, geophone));
  }

  // ---- results of the last step (the rest: AdaptiveControllerBase) ----
  const DofVec& sigma() const { return sigma_; }  // sigma-hat of eq. (16)
  const DofVec& manifold_state() const { return manifold_.z(); }
  // True if every value the controller holds is finite (tests and diagnostics; not for step()).
  bool all_states_finite() const { return law_.all_finite() && manifold_.z().allFinite() && sigma_.allFinite(); }

  // ---- configuration facts (the rest: AdaptiveControllerBase) ----
  // Eq. (17) for DOF i with the geophone the loop actually sees (corrected or raw).
  GeophoneStability geophone_stability_of(Eigen::Index i) const { return stability_[static_cast<std::size_t>(i)]; }

  // ---- snapshots (snapshot.hpp; README "Snapshots and warm start") ----
  // The whole state into s: noexcept, no allocation. TooLarge if a Dynamic-size controller's state
  // exceeds s's capacity (the message names the capacity needed).
  template <std::size_t Capacity>
  SnapshotStatus snapshot(Snapshot<Scalar, NDof, NAct, NPar, Capacity>& s) const noexcept {
    return snapshot_detail::take<Scalar>(*this, SnapshotLaw::ModelReaching, fingerprint_, s);
  }
  // Puts the controller exactly where the snapshot's was: the next step() returns, bit for bit,
  // what the original's would have. Refused, with the controller untouched, for a snapshot of
  // another format, precision, law, size or configuration (the differing field named).
  // noexcept, no allocation: usable for a restart on the real-time path.
  template <std::size_t Capacity>
  SnapshotStatus restore(const Snapshot<Scalar, NDof, NAct, NPar, Capacity>& s) noexcept {
    return snapshot_detail::restore<Scalar>(*this, SnapshotLaw::ModelReaching, fingerprint_, s);
  }
  // One hash per configuration field of the configuration this controller was configured with.
  const ConfigFingerprint& config_fingerprint() const { return fingerprint_; }
  // Every state, in a fixed order (the shared law's, then the manifold and sigma-hat).
  template <class V>
  void visit_state(V&& v) {
    this->visit_law_state(v);
    manifold_.visit_state(v);
    v(sigma_);
  }

 private:
  // One sample of step(), before its status is counted.
  template <typename D, typename G>
  SKYREACH_ALWAYS_INLINE StepStatus step_sample(const Eigen::MatrixBase<D>& relative_displacement,
                                                const Eigen::MatrixBase<G>& geophone) noexcept {
    if (!law_.configured()) return law_.not_configured();
    eigen_assert(relative_displacement.size() == law_.dofs() && geophone.size() == law_.dofs());
    const StepStatus front = law_.admit(relative_displacement, geophone);
    if (front != StepStatus::Ok) return front;

    const RegressorSignals<Scalar, NDof>& signals = law_.signals();
    manifold_.step(signals.displacement);
    if (law_.take_seat()) manifold_.seat(law_.corrected_velocity());
    manifold_.sigma(law_.corrected_velocity(), sigma_);
    return law_.conclude(
        sigma_, [this]() noexcept { return manifold_.state_magnitude(); },
        [this](DofVec& mass_signal) noexcept { manifold_.mass_signal(law_.signals().displacement, mass_signal); },
        [this]() noexcept { restore(); });
  }

  // Eq. (17) per DOF and the manifold; the shared fields are already valid.
  ConfigStatus configure_manifold(const Config& c) {
    const Eigen::Index n = law_.dofs();
    if (!manifold_.resize(n) || !fit_size(sigma_, n, 1))
      return ConfigStatus::error(ConfigCode::SizeMismatch, "target_frequency_hz", "DOF count does not fit");
    for (Eigen::Index i = 0; i < n; ++i) {
      const SkyhookTarget& t = law_.target(i);
      const typename Law::GeophoneCorner& g = law_.loop_geophone(i);
      const GeophoneStability st = geophone_stability(t, g.omega, g.zeta);
      stability_[static_cast<std::size_t>(i)] = st;
      if (!st.stable() && !c.allow_unstable_geophone) {
        // Largest geophone corner that satisfies (17) for this target and geophone damping.
        const double fg = g.omega / (2.0 * pi);
        const double fg_max = c.target_frequency_hz(i) / st.bound;
        return ConfigStatus::error(
            ConfigCode::GeophoneUnstable, c.geophone_correction ? "corrected_frequency_hz" : "geophone_frequency_hz",
            "DOF %d: eq. (17) requires omega_s/omega_g > zeta_s/zeta_g + zeta_g/zeta_s, but %.4g/%.4g = %.4g <= "
            "%.4g; the loop on the manifold would be unstable. %s below %.4g Hz, or set allow_unstable_geophone = "
            "true to study it",
            static_cast<int>(i), c.target_frequency_hz(i), fg, st.ratio, st.bound,
            c.geophone_correction ? "Set corrected_frequency_hz"
                                  : "Enable geophone_correction with corrected_frequency_hz",
            fg_max);
      }
      ConfigStatus s = manifold_.configure_channel(i, t, c.sample_rate_hz, "target_frequency_hz");
      if (!s) return s;
    }
    return ConfigStatus::success();
  }

  // After a numeric fault (the law has restored its front end on this sample): the manifold seated
  // on it, sigma = 0.
  SKYREACH_COLD void restore() noexcept {
    manifold_.restore(law_.signals().displacement, law_.corrected_velocity());
    sigma_.setZero();
  }

  DynamicManifold<Scalar, NDof> manifold_;
  DofVec sigma_;
  GeophoneStability stability_[Law::kMaxDofForStatic]{};
  ConfigFingerprint fingerprint_{};  // of the configuration (snapshots)
};

template <typename Scalar, int NDof, int NAct, int NPar>
ConfigStatus Controller<Scalar, NDof, NAct, NPar>::configure(const Config& cfg) {
  ConfigStatus s = law_.configure(cfg);
  if (s) s = configure_manifold(cfg);
  fingerprint_ = s ? controller_config_fingerprint(cfg) : ConfigFingerprint{};
  law_.set_configured(s.ok());
  if (s) reset();
  return s;
}

// Common instantiations (SdofConfig and DynamicConfig: adaptive_law.hpp).
using SdofController = Controller<double, 1, 1, 4>;
using SdofControllerF = Controller<float, 1, 1, 4>;
using DynamicController = Controller<double, Dynamic, Dynamic, Dynamic>;

// Compiled in a library where one of these says so (compiled_laws.hpp).
#if defined(SKYREACH_DYNAMIC_LAWS_COMPILED)
SKYREACH_DYNAMIC_LAW_SIZES(SKYREACH_DECLARE_COMPILED, Controller)
#endif
#if defined(SKYREACH_FIXED_LAWS_COMPILED)
SKYREACH_SDOF_LAW_SIZES(SKYREACH_DECLARE_COMPILED, Controller)
SKYREACH_MDOF_CONTROLLER_SIZES(SKYREACH_DECLARE_COMPILED)
#endif

}  // namespace skyreach
