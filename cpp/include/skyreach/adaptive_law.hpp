// What the two adaptive controllers share: the measurement front end, engagement and faults, and
// the Slotine-Li law itself for a composite error s (their configuration: config.hpp):
//
//   v-hat   = correction network (geophone)                 section III, eq. (15)-(16)
//   d'      = s/(1 + tau s) d                                 section III (pole at 1.5 kHz)
//   Y       = [d, d', mass signal, sgn(d')]                   eq. (5)/(19), regressor.hpp
//   u       = B+ (Y a-hat - k_d s)                            eq. (10)
//   a-hat  <- a-hat - T P Y^T s                               eq. (12), adaptation.hpp
//
// The controllers differ only in s and the mass signal: the model-reaching one (controller.hpp)
// takes s = sigma-hat of its dynamic manifold (eq. 16), the model-reference one
// (model_reference.hpp) the composite tracking error of a reference model. AdaptiveLaw is a building
// block of both, not a controller: it has no step() of its own (the accessors both controllers
// share: controller_base.hpp).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "adaptation.hpp"
#include "config.hpp"
#include "filters.hpp"
#include "regressor.hpp"
#include "sensor_faults.hpp"
#include "skyhook_target.hpp"
#include "status.hpp"
#include "types.hpp"
#include "validation.hpp"

namespace skyreach {

template <typename Scalar, int NDof, int NAct, int NPar>
class AdaptiveLaw {
 public:
  using Config = ControllerConfig<NDof, NAct, NPar>;
  using DofVec = Vector<Scalar, NDof>;
  using ActVec = Vector<Scalar, NAct>;
  using ParamVec = Vector<Scalar, NPar>;
  // Per-DOF design facts live in arrays of this capacity, so fixed-size controllers hold no heap.
  static constexpr int kMaxDofForStatic = NDof == Dynamic ? 64 : NDof;

  // Validates every ControllerConfig field except the geophone stability condition (which depends
  // on the law: eq. (17) for the manifold, another for tracking) and builds the filters, B+, the
  // regressor and the adaptation. Leaves the law unconfigured: the controller calls
  // set_configured() once its own part is valid too.
  ConfigStatus configure(const Config& c) {
    configured_ = false;
    ConfigStatus s = check_positive("sample_rate_hz", c.sample_rate_hz, "sample rate (Hz)");
    if (!s) return s;
    const Eigen::Index n = c.target_frequency_hz.size();
    if (n < 1 || (NDof != Dynamic && n != NDof))
      return ConfigStatus::error(ConfigCode::SizeMismatch, "target_frequency_hz",
                                 "needs one entry per DOF (%d), got %d", NDof == Dynamic ? -1 : NDof,
                                 static_cast<int>(n));
    if (n > kMaxDofForStatic)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "target_frequency_hz",
                                 "at most %d DOF are supported, got %d", kMaxDofForStatic, static_cast<int>(n));
    struct NamedVec {
      const char* name;
      const Vector<double, NDof>* v;
      const char* what;
    };
    const NamedVec per_dof[] = {
        {"target_frequency_hz", &c.target_frequency_hz, "target natural frequency (Hz)"},
        {"target_damping", &c.target_damping, "target damping ratio"},
        {"geophone_frequency_hz", &c.geophone_frequency_hz, "geophone natural frequency (Hz)"},
        {"geophone_damping", &c.geophone_damping, "geophone damping ratio"},
        {"corrected_frequency_hz", &c.corrected_frequency_hz, "corrected geophone frequency (Hz)"},
        {"corrected_damping", &c.corrected_damping, "corrected geophone damping ratio"},
    };
    for (const NamedVec& f : per_dof) {
      const bool needed = c.geophone_correction || (f.v != &c.corrected_frequency_hz && f.v != &c.corrected_damping);
      if (!needed) continue;
      s = check_shape(f.name, *f.v, n, 1);
      if (!s) return s;
      s = check_positive_entries(f.name, *f.v, f.what);
      if (!s) return s;
    }
    s = check_positive("relative_velocity_pole_hz", c.relative_velocity_pole_hz, "relative-velocity pole (Hz)");
    if (!s) return s;

    // Sizes.
    n_ = n;
    if (!correction_.resize(n) || !relative_velocity_filter_.resize(n) || !fit_size(v_hat_, n, 1) ||
        !fit_size(force_, n, 1))
      return ConfigStatus::error(ConfigCode::SizeMismatch, "target_frequency_hz", "DOF count does not fit");
    signals_.resize(n);

    // Targets (the manifold's poles, or the reference model's), filters.
    for (Eigen::Index i = 0; i < n; ++i) {
      const SkyhookTarget t = SkyhookTarget::from_hz(c.target_frequency_hz(i), c.target_damping(i));
      targets_[static_cast<std::size_t>(i)] = t;
      loop_geophone_[static_cast<std::size_t>(i)] = {
          2.0 * pi * (c.geophone_correction ? c.corrected_frequency_hz(i) : c.geophone_frequency_hz(i)),
          c.geophone_correction ? c.corrected_damping(i) : c.geophone_damping(i)};
      if (t.cbar() / (2.0 * pi) > max_corner_fraction_of_sample_rate * c.sample_rate_hz)
        return ConfigStatus::error(ConfigCode::SampleRateTooLow, "target_frequency_hz",
                                   "DOF %d: the target pole C-bar/(2 pi) = %g Hz is above fs/4 = %g Hz; lower the "
                                   "target or raise sample_rate_hz",
                                   static_cast<int>(i), t.cbar() / (2.0 * pi),
                                   max_corner_fraction_of_sample_rate * c.sample_rate_hz);
      if (c.geophone_correction) {
        // The network's zero is the raw geophone's corner, its pole the corrected one: name the one
        // that is too fast for the sample rate (the filter's own check would blame the rate).
        const double corners[2] = {c.geophone_frequency_hz(i), c.corrected_frequency_hz(i)};
        const char* names[2] = {"geophone_frequency_hz", "corrected_frequency_hz"};
        for (int k = 0; k < 2; ++k)
          if (corners[k] > max_corner_fraction_of_sample_rate * c.sample_rate_hz)
            return ConfigStatus::error(ConfigCode::SampleRateTooLow, names[k],
                                       "DOF %d: %g Hz is above fs/4 = %g Hz; lower it or raise sample_rate_hz to at "
                                       "least %g Hz",
                                       static_cast<int>(i), corners[k],
                                       max_corner_fraction_of_sample_rate * c.sample_rate_hz,
                                       corners[k] / max_corner_fraction_of_sample_rate);
        s = correction_.configure_channel(
            i,
            design::geophone_correction(2.0 * pi * c.geophone_frequency_hz(i), c.geophone_damping(i),
                                        2.0 * pi * c.corrected_frequency_hz(i), c.corrected_damping(i)),
            c.sample_rate_hz, "sample_rate_hz", "corrected_frequency_hz");
        if (!s) return s;
      }
      const double tau = 1.0 / (2.0 * pi * c.relative_velocity_pole_hz);
      s = relative_velocity_filter_.configure_channel(i, design::derivative(tau), c.sample_rate_hz,
                                                      "relative_velocity_pole_hz");
      if (!s) return s;
    }
    correct_geophone_ = c.geophone_correction;

    // k_d, eq. (10).
    s = check_shape("kd", c.kd, n, n);
    if (!s) return s;
    s = check_spd("kd", c.kd, "k_d");
    if (!s) return s;
    s = check_all_in_precision<Scalar>("kd", c.kd.diagonal(), "k_d diagonal", true);
    if (!s) return s;
    s = check_all_in_precision<Scalar>("kd", c.kd, "k_d", false);
    if (!s) return s;
    fit_size(kd_, n, n);
    kd_ = c.kd.template cast<Scalar>();

    s = configure_actuators(c);
    if (!s) return s;

    // Regressor and adaptation, eqs. (5), (12).
    s = regressor_.configure(n, c.structure);
    if (!s) return s;
    const Eigen::Index p = regressor_.parameters();
    if (!adaptation_.resize(p) || !fit_size(gradient_, p, 1))
      return ConfigStatus::error(ConfigCode::SizeMismatch, "P", "parameter count does not fit");
    if (c.adaptation) {
      s = adaptation_.configure(c.P, c.initial_estimates, c.sample_rate_hz);
    } else {
      // P is never applied: check its shape only, and give the (idle) update a valid gain.
      s = check_shape("P", c.P, p, p);
      if (!s) return s;
      s = adaptation_.configure(Matrix<double, NPar, NPar>::Identity(p, p), c.initial_estimates, c.sample_rate_hz);
    }
    if (!s) return s;
    adapt_ = c.adaptation;
    // Robust options: the update's only when it runs (with adaptation off a-hat never moves).
    if (c.adaptation) {
      RobustAdaptationConfig<NPar> robust;
      robust.projection = c.projection;
      robust.projection_min = &c.projection_min;
      robust.projection_max = &c.projection_max;
      robust.projection_radius = &c.projection_radius;
      robust.projection_tolerance = c.projection_tolerance;
      robust.nominal_estimates = &c.nominal_estimates;
      robust.leakage = c.leakage;
      robust.leakage_rate = c.leakage_rate;
      s = adaptation_.configure_robust(robust, c.sample_rate_hz);
      if (!s) return s;
    }
    const struct {
      const char* name;
      double value;
      const char* what;
    } layers[2] = {{"dead_zone", c.dead_zone, "the dead-zone on sigma-hat (m/s)"},
                   {"friction_boundary_layer", c.friction_boundary_layer, "the friction boundary layer phi (m/s)"}};
    for (const auto& l : layers) {
      if (!finite(l.value) || l.value < 0.0)
        return ConfigStatus::error(finite(l.value) ? ConfigCode::InvalidRange : ConfigCode::NotFinite, l.name,
                                   "%s must be a finite number >= 0 (0: off), got %g; size it from the sensor noise "
                                   "(README \"Robust adaptation\")",
                                   l.what, l.value);
    }
    s = check_in_precision<Scalar>("dead_zone", c.dead_zone, "the dead-zone (m/s)", true);
    if (!s) return s;
    dead_zone_ = static_cast<Scalar>(c.dead_zone);
    if (c.friction_boundary_layer > 0.0) {
      s = check_in_precision<Scalar>("friction_boundary_layer", 1.0 / c.friction_boundary_layer, "1/phi", true);
      if (!s) return s;
    }
    inv_friction_layer_ =
        c.friction_boundary_layer > 0.0 ? static_cast<Scalar>(1.0 / c.friction_boundary_layer) : Scalar(0);
    if (!fit_size(sigma_dz_, n, 1))
      return ConfigStatus::error(ConfigCode::SizeMismatch, "target_frequency_hz", "DOF count does not fit");
    sigma_dz_.setZero();

    if (c.fault_output != FaultOutput::Zero && c.fault_output != FaultOutput::HoldLast)
      return ConfigStatus::error(ConfigCode::InvalidOption, "fault_output", "must be Zero or HoldLast");

    // Plausible input ranges (the model-reference law's base-velocity bound is checked here too, so
    // that both laws accept the same configurations).
    s = configure_bound("max_relative_displacement", c.max_relative_displacement, default_max_relative_displacement,
                        "m", max_displacement_);
    if (s)
      s = configure_bound("max_geophone_velocity", c.max_geophone_velocity, default_max_geophone_velocity, "m/s",
                          max_geophone_);
    if (s)
      s = configure_bound("max_base_velocity", c.max_base_velocity, default_max_base_velocity, "m/s",
                          max_base_velocity_);
    if (!s) return s;
    if (!fit_size(d_in_, n, 1) || !fit_size(g_in_, n, 1))
      return ConfigStatus::error(ConfigCode::SizeMismatch, "target_frequency_hz", "DOF count does not fit");
    d_in_.setZero();
    g_in_.setZero();
    s = faults_.configure(c, max_displacement_, max_geophone_);
    if (!s) return s;
    disengage_after_ = c.disengage_after_faults;
    if (c.recovery_samples < 0)
      return ConfigStatus::error(ConfigCode::InvalidRange, "recovery_samples",
                                 "must be 0 (resume at once) or a sample count > 0, got %d; ~1.4 s of samples "
                                 "settles the paper's corrected geophone",
                                 c.recovery_samples);
    recovery_samples_ = c.recovery_samples;
    fault_output_ = c.fault_output;
    freeze_when_saturated_ = c.freeze_adaptation_when_saturated;
    reseat_after_fault_ = c.reseat_after_fault;
    sample_rate_hz_ = c.sample_rate_hz;
    return ConfigStatus::success();
  }

  void set_configured(bool configured) { configured_ = configured; }
  bool configured() const { return configured_; }

  // ---- engagement (shared semantics: seat the controller's error at zero on engage) ----
  void engage() noexcept {
    if (!engaged_) seat_pending_ = true;
    engaged_ = true;
    fault_run_ = 0;  // re-armed: disengage_after_faults counts from here
  }
  void disengage() noexcept {
    engaged_ = false;
    seat_pending_ = false;
    last_good_output_.setZero();  // disengaged, the safe output is zero in both fault modes
  }
  bool engaged() const { return engaged_; }

  // True once per engagement (and after a faulted sample, if reseat_after_fault): the controller
  // then seats its manifold or reference model so that its error is 0 at this sample.
  bool take_seat() noexcept {
    if (recovering_ > 0) return false;  // the seat waits for the end of the recovery
    const bool seat = engaged_ && (seat_pending_ || fault_pending_reseat_);
    seat_pending_ = false;
    fault_pending_reseat_ = false;
    return seat;
  }

  // Filters to rest, a-hat to a-hat(0), disengaged.
  void reset() noexcept {
    correction_.reset_zero();
    relative_velocity_filter_.reset_zero();
    adaptation_.reset();
    adaptation_.clear_scratch();
    output_.setZero();
    last_good_output_.setZero();
    force_.setZero();
    gradient_.setZero();
    d_in_.setZero();
    g_in_.setZero();
    v_hat_.setZero();
    signals_.displacement.setZero();
    signals_.relative_velocity.setZero();
    signals_.mass_signal.setZero();
    signals_.friction_signal.setZero();
    engaged_ = false;
    seat_pending_ = false;
    fault_pending_reseat_ = false;
    front_end_reseat_pending_ = false;
    recovering_ = 0;
    faults_.reset();
    counters_ = StepCounters{};
    fault_run_ = 0;
    status_ = configured_ ? StepStatus::Disengaged : StepStatus::NotConfigured;
    last_status_ = no_status;  // the first sample starts an episode
  }

  // ---- the per-sample pieces, in the order a controller's step() calls them ----
  SKYREACH_COLD StepStatus not_configured() noexcept {
    output_.setZero();
    return status_ = StepStatus::NotConfigured;
  }

  // One input vector in Scalar into `out`, tiny values flushed to 0 (branch-free); false if any entry
  // is outside its plausible range [-bound, bound] (NaN and Inf included: the comparison fails).
  template <typename In, typename Out, typename Bound>
  static bool take_channel(const Eigen::MatrixBase<In>& in, Out& out, const Bound& bound) noexcept {
    const Scalar tiny = flush_offset<Scalar>();
    bool ok = true;
    for (Eigen::Index i = 0; i < out.size(); ++i) {
      const Scalar x = static_cast<Scalar>(in(i));
      ok &= std::abs(x) <= bound(i);
      out(i) = flush_tiny(x, tiny);
    }
    return ok;
  }

  // The gap-sensor and geophone samples, in Scalar; false (an input fault) if either is outside its
  // plausible range. Cast first: a double sample beyond float's range becomes Inf and is refused.
  template <typename D, typename G>
  bool take(const Eigen::MatrixBase<D>& relative_displacement, const Eigen::MatrixBase<G>& geophone) noexcept {
    const bool d_ok = take_channel(relative_displacement, d_in_, max_displacement_);
    const bool g_ok = take_channel(geophone, g_in_, max_geophone_);
    return d_ok & g_ok;  // one branch for both
  }

  // A sample outside its plausible range (NaN and Inf included) must reach neither the filters nor
  // a-hat: every state is held (the copies of the refused sample are zeroed).
  SKYREACH_COLD StepStatus input_fault() noexcept {
    d_in_.setZero();
    g_in_.setZero();
    apply_safe_output();
    if (reseat_after_fault_) fault_pending_reseat_ = true;
    faults_.skip();
    return status_ = StepStatus::InputFault;
  }

  // The sensor-fault detectors on the sample take() accepted (sensor_faults.hpp): Ok, or the fault.
  // One branch when they are all off.
  StepStatus check_sensors() noexcept { return faults_.enabled() ? faults_.check(d_in_, g_in_) : StepStatus::Ok; }

  // A sample the detectors refused: handled as an input fault (safe output, every state and a-hat
  // held), with its own status. A sensor fault can last long (a frozen or disconnected sensor), so
  // with reseat_after_fault the relative-velocity estimator is re-seated on the first good sample
  // too (d' = 0 there), not only the manifold or reference model: a d' filter fed the recovered
  // reading after a long hold would see the whole accumulated change in one step.
  SKYREACH_COLD StepStatus sensor_fault(StepStatus fault) noexcept {
    d_in_.setZero();
    g_in_.setZero();
    apply_safe_output();
    if (reseat_after_fault_) fault_pending_reseat_ = front_end_reseat_pending_ = true;
    recovering_ = recovery_samples_;  // counted from the last faulted sample
    return status_ = fault;
  }

  // True while the law waits for its front end to settle after a sensor fault (recovery_samples).
  bool recovering() const noexcept { return recovering_ > 0; }

  // One sample of that wait, engaged: the safe output, a-hat held; `healthy` and `restore` as for
  // disengaged(). The seat (take_seat()) comes on the first sample after it.
  template <typename Restore>
  SKYREACH_COLD StepStatus recovering_sample(bool healthy, Restore&& restore) noexcept {
    --recovering_;
    if (!healthy) return numeric_fault(restore);
    apply_safe_output();
    return status_ = StepStatus::Recovering;
  }

  // The front of every sample, shared by the two laws: the readings taken (take()) and checked
  // (check_sensors()), then measured (measure()). Ok, or the fault's status with the safe output
  // set; `other_inputs_ok` false (a controller's own extra reading was refused) is an input fault.
  template <typename D, typename G>
  SKYREACH_ALWAYS_INLINE StepStatus admit(const Eigen::MatrixBase<D>& d, const Eigen::MatrixBase<G>& g,
                                          bool other_inputs_ok = true) noexcept {
    if (!take(d, g) || !other_inputs_ok) return input_fault();
    const StepStatus sensors = check_sensors();
    if (sensors != StepStatus::Ok) return sensor_fault(sensors);
    measure();
    return StepStatus::Ok;
  }

  // The end of every sample the front accepted, shared by the two laws, once the controller has
  // stepped its own states (manifold or reference model) and formed its error s: disengaged,
  // recovering (safe output, a-hat held), or the law (10), (12). `own_magnitude()` is the sum of
  // the controller's own states' magnitudes (asked only off the engaged path),
  // `set_mass_signal(signals().mass_signal)` writes its part of the regressor, `restore` as for
  // numeric_fault().
  template <typename S, typename OwnMagnitude, typename SetMassSignal, typename Restore>
  SKYREACH_ALWAYS_INLINE StepStatus conclude(const Eigen::MatrixBase<S>& s, OwnMagnitude&& own_magnitude,
                                             SetMassSignal&& set_mass_signal, Restore&& restore) noexcept {
    if (!engaged_) return disengaged(state_healthy(state_magnitude() + own_magnitude()), restore);
    if (recovering()) return recovering_sample(state_healthy(state_magnitude() + own_magnitude()), restore);
    set_mass_signal(signals_.mass_signal);
    return apply(s, restore);  // every state enters u linearly: u's check covers them
  }

  // Every step() ends here: the sample's status counted (StepCounters), and after
  // disengage_after_faults faulted samples in a row the law disengages itself (a trip). The steady
  // state (the same status as the last sample, not a fault) costs two increments and two tests.
  StepStatus finish(StepStatus s) noexcept {
    const int k = static_cast<int>(s);
    ++counters_.steps;
    ++counters_.samples[k];
    if (s != last_status_) status_changed(s);
    if ((fault_mask >> k) & 1u) count_faulted_sample();
    return s;
  }

  // Front end on the samples take() accepted: v-hat, d' and the displacement signal.
  void measure() noexcept {
    if (front_end_reseat_pending_) reseat_front_end();
    if (correct_geophone_)
      correction_.step(g_in_, v_hat_);
    else
      v_hat_ = g_in_;
    relative_velocity_filter_.step(d_in_, signals_.relative_velocity);
    signals_.displacement = d_in_;
  }

  // Health of the front end's states (sum of magnitudes; see state_healthy()).
  Scalar state_magnitude() const noexcept {
    return correction_.state_magnitude() + relative_velocity_filter_.state_magnitude();
  }
  // False if a state is NaN, Inf or within 2^10 of overflow (one comparison for all of them).
  static bool state_healthy(Scalar magnitude) noexcept { return std::abs(magnitude) <= overflow_threshold<Scalar>(); }

  // Disengaged: zero output; `healthy` from state_healthy() over every state; `restore` as for
  // numeric_fault().
  template <typename Restore>
  StepStatus disengaged(bool healthy, Restore&& restore) noexcept {
    output_.setZero();
    last_good_output_.setZero();
    if (recovering_ > 0) --recovering_;  // the front end settles whether engaged or not
    if (!healthy) return numeric_fault(restore);
    return status_ = StepStatus::Disengaged;
  }

  // A non-finite (or about to overflow) value anywhere: safe output, and the front end restored on
  // the current sample, which take() accepted: the geophone correction's states to zero (v-hat = the
  // reading, its high-frequency gain), the relative-velocity estimator at rest at d (d' = 0). a-hat
  // is always finite (update() refuses otherwise), but if this is the second numeric fault in a row
  // the estimates themselves overflow the law: a-hat goes back to a-hat(0). The controller then
  // re-seats its manifold or reference model on this sample (s = 0): `restore()`, called last, so
  // that the next sample goes on. (A callback rather than a status test in step(): no cost unless
  // the fault happens.)
  template <typename Restore>
  SKYREACH_COLD StepStatus numeric_fault(Restore&& restore) noexcept {
    const bool again = status_ == StepStatus::NumericFault;
    apply_safe_output();
    correction_.reset_passthrough(g_in_);
    relative_velocity_filter_.reset(d_in_);
    v_hat_ = g_in_;
    signals_.displacement = d_in_;
    signals_.relative_velocity.setZero();
    signals_.mass_signal.setZero();
    signals_.friction_signal.setZero();
    force_.setZero();
    gradient_.setZero();
    adaptation_.clear_scratch();
    if (again) adaptation_.reset();
    fault_pending_reseat_ = false;  // re-seated now
    restore();
    return status_ = StepStatus::NumericFault;
  }

  // The law for composite error s, with signals().mass_signal already set by the controller:
  // u = B+ (Y a-hat - k_d s), clamped; then a-hat <- a-hat - T P Y^T s (eq. 12) unless adaptation is
  // off or frozen by saturation. Every state (filters, manifold or reference model, a-hat) enters u
  // through sums and products, which keep NaN and Inf, so u's check is the fixed-cost check of them
  // all: a u that is not finite, or within 2^10 of overflow, is a NumericFault. On a NumericFault
  // the output is the safe output, never the partly computed one.
  template <typename S, typename Restore>
  StepStatus apply(const Eigen::MatrixBase<S>& s, Restore&& restore) noexcept {
    if (inv_friction_layer_ > Scalar(0)) {
      for (Eigen::Index i = 0; i < n_; ++i)  // sat(d'/phi); NaN stays NaN (caught with u)
        signals_.friction_signal(i) = clamp_unit(signals_.relative_velocity(i) * inv_friction_layer_);
    } else {
      for (Eigen::Index i = 0; i < n_; ++i) {
        const Scalar v = signals_.relative_velocity(i);
        signals_.friction_signal(i) = Scalar((v > Scalar(0)) - (v < Scalar(0)));  // sgn, sgn(0) = 0
      }
    }

    // Eq. (10): u = B+ (Y a-hat - k_d s).
    regressor_.apply(signals_, adaptation_.estimates(), force_);
    force_.noalias() -= kd_ * s;
    output_.noalias() = B_pinv_ * force_;
    if (!state_healthy(magnitude_sum(output_))) return numeric_fault(restore);
    bool saturated = false;
    for (Eigen::Index j = 0; j < r_; ++j) {
      if (output_(j) > output_max_(j)) {
        output_(j) = output_max_(j);
        saturated = true;
      } else if (output_(j) < output_min_(j)) {
        output_(j) = output_min_(j);
        saturated = true;
      }
    }

    // Eq. (12): a-hat <- a-hat - T P Y^T s.
    if (adapt_ && !(saturated && freeze_when_saturated_)) {
      if (dead_zone_ > Scalar(0)) {
        for (Eigen::Index i = 0; i < n_; ++i) {  // continuous: 0 inside, s -/+ dead_zone outside
          const Scalar si = s(i);
          sigma_dz_(i) = si - std::min(std::max(si, -dead_zone_), dead_zone_);
        }
        regressor_.transpose_apply(signals_, sigma_dz_, gradient_);
      } else {
        regressor_.transpose_apply(signals_, s, gradient_);
      }
      Scalar sigma_norm(0);
      if (adaptation_.leakage() == Leakage::E) sigma_norm = s.norm();
      if (!adaptation_.update(gradient_, sigma_norm)) return numeric_fault(restore);  // a-hat untouched, u not applied
    }
    last_good_output_ = output_;
    return status_ = saturated ? StepStatus::Saturated : StepStatus::Ok;
  }

  // ---- snapshots and warm start (snapshot.hpp; this block: the snapshot helper's) ----
  // Every value that influences a later step, and every result of the last step that the
  // controllers' accessors return, in a fixed order: the one list of "what is the state" that
  // snapshot() and restore() copy. Configuration-derived values are not state (restore() needs a
  // controller configured identically). force_, gradient_, d_in_, g_in_, sigma_dz_ and the
  // adaptation's scratch are rewritten before any use in every step(), so they are left out.
  template <class V>
  void visit_state(V&& v) {
    correction_.visit_state(v);
    relative_velocity_filter_.visit_state(v);
    adaptation_.visit_state(v);
    signals_.visit_state(v);
    v(v_hat_);
    v(output_);
    v(last_good_output_);  // what fault_output = HoldLast holds
    // Fault handling: detectors, counters, the fault run toward disengage_after_faults.
    faults_.visit_state(v);
    v(counters_);
    v(fault_run_);
    v(recovering_);
    v(last_status_);
    v(front_end_reseat_pending_);
    // Engagement (a pending seat included) and the last status (a second numeric fault in a row
    // resets a-hat).
    v(engaged_);
    v(seat_pending_);
    v(fault_pending_reseat_);
    v(status_);
  }
  // a-hat from outside (a warm start), checked: GradientAdaptation::set_estimates.
  template <typename A>
  ConfigStatus set_estimates(const Eigen::MatrixBase<A>& a) noexcept {
    return adaptation_.set_estimates(a);
  }
  // ---- end of the snapshot block ----

  // ---- results of the last step ----
  const StepCounters& counters() const { return counters_; }
  const ActVec& output() const { return output_; }
  const ActVec& last_good_output() const { return last_good_output_; }
  const ParamVec& gradient() const { return gradient_; }
  const DofVec& displacement_input() const { return d_in_; }  // the accepted sample, in Scalar
  const DofVec& geophone_input() const { return g_in_; }
  const DofVec& corrected_velocity() const { return v_hat_; }
  const ParamVec& estimates() const { return adaptation_.estimates(); }
  const RegressorSignals<Scalar, NDof>& signals() const { return signals_; }
  RegressorSignals<Scalar, NDof>& signals() { return signals_; }
  StepStatus status() const { return status_; }

  // True if every value the law holds is finite (filters, signals, estimates, output, last good
  // output, scratch): for tests and diagnostics, not the real-time path.
  bool all_finite() const {
    return correction_.state().allFinite() && relative_velocity_filter_.state().allFinite() &&
           signals_.displacement.allFinite() && signals_.relative_velocity.allFinite() &&
           signals_.mass_signal.allFinite() && signals_.friction_signal.allFinite() && v_hat_.allFinite() &&
           force_.allFinite() && output_.allFinite() && last_good_output_.allFinite() && gradient_.allFinite() &&
           adaptation_.estimates().allFinite() && d_in_.allFinite() && g_in_.allFinite();
  }

  // ---- configuration facts ----
  Eigen::Index dofs() const { return n_; }
  Eigen::Index actuators() const { return r_; }
  // Plausible input ranges (Scalar), per DOF.
  const DofVec& max_relative_displacement() const { return max_displacement_; }
  const DofVec& max_geophone_velocity() const { return max_geophone_; }
  const DofVec& max_base_velocity() const { return max_base_velocity_; }
  double sample_rate_hz() const { return sample_rate_hz_; }
  bool adaptation() const { return adapt_; }
  const GradientAdaptation<Scalar, NPar>& adaptation_law() const { return adaptation_; }
  const Regressor<Scalar, NDof, NPar>& regressor() const { return regressor_; }
  const Matrix<Scalar, NAct, NDof>& B_pinv() const { return B_pinv_; }
  const FilterBank<Scalar, 2, NDof>& correction_filter() const { return correction_; }
  const FilterBank<Scalar, 1, NDof>& relative_velocity_estimator() const { return relative_velocity_filter_; }
  const SkyhookTarget& target(Eigen::Index i) const { return targets_[static_cast<std::size_t>(i)]; }
  // The geophone the loop actually sees for DOF i (corrected, or raw with the correction off): its
  // corner omega_g (rad/s) and damping zeta_g.
  struct GeophoneCorner {
    double omega = 0.0, zeta = 0.0;
  };
  const GeophoneCorner& loop_geophone(Eigen::Index i) const { return loop_geophone_[static_cast<std::size_t>(i)]; }

 private:
  // The StepStatus values is_fault() holds, as bits (one test per sample in finish()).
  static constexpr std::uint32_t fault_mask =
      (1u << static_cast<int>(StepStatus::InputFault)) | (1u << static_cast<int>(StepStatus::NumericFault)) |
      (1u << static_cast<int>(StepStatus::ClippedInput)) | (1u << static_cast<int>(StepStatus::FrozenInput)) |
      (1u << static_cast<int>(StepStatus::SpikeInput)) | (1u << static_cast<int>(StepStatus::GeophoneDisconnected));

  // A new episode: counted; a run of faulted samples ends at the first sample that is not one.
  SKYREACH_COLD void status_changed(StepStatus s) noexcept {
    ++counters_.episodes[static_cast<int>(s)];
    last_status_ = s;
    if (!((fault_mask >> static_cast<int>(s)) & 1u)) fault_run_ = 0;
  }

  // One more faulted sample in a row; the trip once there are disengage_after_faults of them.
  SKYREACH_COLD void count_faulted_sample() noexcept {
    if (fault_run_ < std::numeric_limits<std::int32_t>::max()) ++fault_run_;
    if (fault_run_ == disengage_after_ && engaged_) {  // a disengaged law has nothing to trip
      disengage();
      ++counters_.trips;
    }
  }

  // After a sensor fault: d' = 0 at the recovered sample (see sensor_fault()).
  SKYREACH_COLD void reseat_front_end() noexcept {
    relative_velocity_filter_.reset(d_in_);
    front_end_reseat_pending_ = false;
  }

  void apply_safe_output() noexcept {
    if (fault_output_ == FaultOutput::HoldLast)
      output_ = last_good_output_;
    else
      output_.setZero();
  }

  // A per-DOF plausible-range bound: n entries (or none: the default), each finite, > 0 and a normal
  // number in Scalar.
  ConfigStatus configure_bound(const char* field, const Vector<double, NDof>& given, double fallback, const char* unit,
                               DofVec& out) {
    const Eigen::Index n = n_;
    fit_size(out, n, 1);
    if (given.size() == 0) {
      out.setConstant(static_cast<Scalar>(fallback));
      return ConfigStatus::success();
    }
    if (given.size() != n)
      return ConfigStatus::error(ConfigCode::SizeMismatch, field,
                                 "needs one bound per DOF (%d), or none for the default %g %s; got %d",
                                 static_cast<int>(n), fallback, unit, static_cast<int>(given.size()));
    char what[96];
    for (Eigen::Index i = 0; i < n; ++i) {
      const double b = given(i);
      if (!(b > 0.0) || !finite(b))
        return ConfigStatus::error(finite(b) ? ConfigCode::NotPositive : ConfigCode::NotFinite, field,
                                   "DOF %d: the largest plausible |sample| must be a finite number > 0 (%s), got %g; "
                                   "e.g. the ADC range over the sensor gain",
                                   static_cast<int>(i), unit, b);
      std::snprintf(what, sizeof what, "the bound of DOF %d (%s)", static_cast<int>(i), unit);
      ConfigStatus s = check_in_precision<Scalar>(field, b, what, true);
      if (!s) return s;
      out(i) = static_cast<Scalar>(b);
    }
    return ConfigStatus::success();
  }

  // B and its right pseudo-inverse B+ = B^T (B B^T)^-1 (eq. 10), and the actuator range.
  ConfigStatus configure_actuators(const Config& c) {
    const Eigen::Index n = n_;
    const Eigen::Index r = c.B.cols();
    if (c.B.rows() != n || r < n || (NAct != Dynamic && r != NAct))
      return ConfigStatus::error(ConfigCode::SizeMismatch, "B",
                                 "B must be n x r with r >= n actuators (n = %d%s), got (%d, %d)", static_cast<int>(n),
                                 NAct == Dynamic ? "" : ", r fixed by the template", static_cast<int>(c.B.rows()),
                                 static_cast<int>(r));
    ConfigStatus s = check_finite("B", c.B);
    if (!s) return s;
    {
      const Matrix<double, NDof, NAct> Bd = c.B.template cast<double>();
      Eigen::JacobiSVD<Matrix<double, NDof, NAct>> svd(Bd);
      const auto sv = svd.singularValues();
      if (!(sv.size() > 0 && sv(sv.size() - 1) > 1e-10 * sv(0)))
        return ConfigStatus::error(ConfigCode::NotFullRowRank, "B",
                                   "B must have full row rank (every DOF actuated independently); its smallest "
                                   "singular value is %g of the largest",
                                   sv.size() > 0 && sv(0) > 0 ? sv(sv.size() - 1) / sv(0) : 0.0);
      const Matrix<double, NDof, NDof> BBt = Bd * Bd.transpose();
      const Matrix<double, NAct, NDof> pinv = Bd.transpose() * BBt.inverse();
      s = check_all_in_precision<Scalar>("B", pinv, "B+ = B^T (B B^T)^-1", false);
      if (!s) return s;
      fit_size(B_pinv_, r, n);
      B_pinv_ = pinv.template cast<Scalar>();
    }
    r_ = r;

    s = check_shape("output_min", c.output_min, r, 1);
    if (!s) return s;
    s = check_shape("output_max", c.output_max, r, 1);
    if (!s) return s;
    for (Eigen::Index j = 0; j < r; ++j) {
      if (std::isnan(c.output_min(j)) || std::isnan(c.output_max(j)))
        return ConfigStatus::error(ConfigCode::NotFinite, "output_min",
                                   "actuator %d: the range must not be NaN (use +/-inf for no clamp)",
                                   static_cast<int>(j));
      if (!(c.output_min(j) < c.output_max(j)))
        return ConfigStatus::error(ConfigCode::InvalidRange, "output_max",
                                   "actuator %d: output_max (%g) must exceed output_min (%g)", static_cast<int>(j),
                                   c.output_max(j), c.output_min(j));
      // A finite end must stay finite in Scalar (+/-inf is the documented "no clamp"), and the range
      // must stay non-empty.
      const char* ends[2] = {"output_min", "output_max"};
      const double v[2] = {c.output_min(j), c.output_max(j)};
      for (int e = 0; e < 2; ++e)
        if (finite(v[e]) && !std::isfinite(static_cast<Scalar>(v[e])))
          return ConfigStatus::error(ConfigCode::NotFinite, ends[e],
                                     "actuator %d: %g overflows the controller's %s (largest finite %g); use inf "
                                     "for no clamp",
                                     static_cast<int>(j), v[e], scalar_name<Scalar>(),
                                     static_cast<double>(std::numeric_limits<Scalar>::max()));
      // The safe output (a fault, disengaged, not yet configured) is 0 (or the last good output,
      // itself in range): a range without 0 could not be kept by it.
      if (!(v[0] <= 0.0 && v[1] >= 0.0))
        return ConfigStatus::error(ConfigCode::InvalidRange, v[0] > 0.0 ? "output_min" : "output_max",
                                   "actuator %d: the range [%g, %g] must contain 0, the safe and disengaged "
                                   "output; command an actuator's bias outside the controller and give the "
                                   "range around it",
                                   static_cast<int>(j), v[0], v[1]);
    }
    fit_size(output_min_, r, 1);
    fit_size(output_max_, r, 1);
    fit_size(output_, r, 1);
    fit_size(last_good_output_, r, 1);
    for (Eigen::Index j = 0; j < r; ++j) {
      // Each end rounded inward to Scalar, so a clamped output never lies outside the double range
      // (nearest rounding of a float end can land just outside it).
      output_min_(j) = round_inward<Scalar>(c.output_min(j), +1);
      output_max_(j) = round_inward<Scalar>(c.output_max(j), -1);
      if (!(output_min_(j) < output_max_(j)))
        return ConfigStatus::error(ConfigCode::InvalidRange, "output_max",
                                   "actuator %d: no %s lies strictly inside [%g, %g]; widen the range",
                                   static_cast<int>(j), scalar_name<Scalar>(), c.output_min(j), c.output_max(j));
    }
    last_good_output_.setZero();
    return ConfigStatus::success();
  }

  // v in T, rounded toward the inside of a range: up (direction +1) for a lower end, down (-1) for
  // an upper one; +/-inf stay.
  template <typename T>
  static T round_inward(double v, int direction) noexcept {
    T t = static_cast<T>(v);
    if (direction > 0 && static_cast<double>(t) < v) t = std::nextafter(t, std::numeric_limits<T>::infinity());
    if (direction < 0 && static_cast<double>(t) > v) t = std::nextafter(t, -std::numeric_limits<T>::infinity());
    return t;
  }

  // min(max(x, -1), 1) that keeps NaN (std::min/max would turn it into a bound).
  static Scalar clamp_unit(Scalar x) noexcept { return x > Scalar(1) ? Scalar(1) : x < Scalar(-1) ? Scalar(-1) : x; }

  // Components.
  FilterBank<Scalar, 2, NDof> correction_;
  FilterBank<Scalar, 1, NDof> relative_velocity_filter_;
  Regressor<Scalar, NDof, NPar> regressor_;
  GradientAdaptation<Scalar, NPar> adaptation_;
  Matrix<Scalar, NDof, NDof> kd_;
  Matrix<Scalar, NAct, NDof> B_pinv_;
  ActVec output_min_, output_max_;

  // Per-sample values.
  RegressorSignals<Scalar, NDof> signals_;
  DofVec v_hat_, force_;
  DofVec d_in_, g_in_;  // the current sample in Scalar, as take() accepted it
  ActVec output_, last_good_output_;
  ParamVec gradient_;
  DofVec max_displacement_, max_geophone_, max_base_velocity_;     // plausible ranges
  DofVec sigma_dz_;                                                // dz(s) of the dead-zone
  Scalar dead_zone_ = Scalar(0), inv_friction_layer_ = Scalar(0);  // 0: off

  // Design facts per DOF.
  SkyhookTarget targets_[kMaxDofForStatic]{};
  GeophoneCorner loop_geophone_[kMaxDofForStatic]{};

  // Sensor faults and counts.
  SensorFaultDetector<Scalar, NDof> faults_;
  StepCounters counters_;
  std::int32_t fault_run_ = 0;                                            // faulted samples in a row
  std::int32_t disengage_after_ = 0;                                      // disengage_after_faults (0: never)
  std::int32_t recovery_samples_ = 0;                                     // recovery_samples
  std::int32_t recovering_ = 0;                                           // samples of recovery left
  static constexpr StepStatus no_status = static_cast<StepStatus>(0xff);  // before the first sample
  StepStatus last_status_ = no_status;
  bool front_end_reseat_pending_ = false;

  Eigen::Index n_ = 0, r_ = 0;
  double sample_rate_hz_ = 0.0;
  bool configured_ = false;
  bool correct_geophone_ = true;
  bool adapt_ = true;
  bool engaged_ = false;
  bool seat_pending_ = false;
  bool fault_pending_reseat_ = false;
  bool reseat_after_fault_ = true;
  bool freeze_when_saturated_ = true;
  FaultOutput fault_output_ = FaultOutput::Zero;
  StepStatus status_ = StepStatus::NotConfigured;
};

}  // namespace skyreach
