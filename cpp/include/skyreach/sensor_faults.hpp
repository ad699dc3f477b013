// Sensor faults beyond NaN and range (issue 10): the faults a real front end has. Per DOF and per
// channel (gap sensor d, geophone g), on the readings that passed the plausible-range check:
//
//   clipped       |x| >= clip_fraction x full scale for clip_samples samples in a row (an ADC at
//                 its rail, or the platform on its stops)
//   frozen        x bit-identical for frozen_samples samples in a row (a stuck converter or a dead
//                 link that repeats its last value; a live reading carries noise of many LSB)
//   spike         |x_k - x_j| > slew (k - j) / fs, j the last sample that passed this test: a reading
//                 cannot move faster than its slew limit, so a glitch is refused and a genuine large
//                 step is accepted again once (k - j) slew / fs has caught up with it
//   disconnected  over a window of disconnect_samples samples, the geophone's range below
//                 disconnect_geophone_range while the gap's range exceeds disconnect_gap_range: the
//                 platform moves relative to the base but its inertial sensor says nothing
//
// Fixed cost per sample (a few comparisons per DOF and channel), no allocation; when every
// detector is off, check() is one branch. The law (adaptive_law.hpp) refuses a faulted sample like
// an input fault, with the fault's own StepStatus.
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "status.hpp"
#include "types.hpp"
#include "validation.hpp"

namespace skyreach {

template <typename Scalar, int NDof>
class SensorFaultDetector {
 public:
  using DofVec = Vector<Scalar, NDof>;
  using Counts = Vector<std::int32_t, NDof>;

  // From the ControllerConfig fields of the same names (adaptive_law.hpp); full scales are the
  // plausible ranges as configured (Scalar). Every field is checked here and named in the error.
  template <class Config>
  ConfigStatus configure(const Config& c, const DofVec& full_scale_d, const DofVec& full_scale_g) {
    enabled_ = false;
    const Eigen::Index n = full_scale_d.size();
    const struct {
      const char* name;
      int value;
      int min;
    } counts[4] = {{"clip_samples", c.clip_samples, 1},
                   {"frozen_samples", c.frozen_samples, 2},
                   {"disconnect_samples", c.disconnect_samples, 2},
                   {"disengage_after_faults", c.disengage_after_faults, 1}};
    for (const auto& k : counts)
      if (k.value < 0 || (k.value > 0 && k.value < k.min))
        return ConfigStatus::error(ConfigCode::InvalidRange, k.name, "must be 0 (off) or a sample count >= %d, got %d",
                                   k.min, k.value);
    if (c.clip_samples > 0 && !(c.clip_fraction > 0.0 && c.clip_fraction <= 1.0))
      return ConfigStatus::error(finite(c.clip_fraction) ? ConfigCode::InvalidRange : ConfigCode::NotFinite,
                                 "clip_fraction",
                                 "must be in (0, 1]: the fraction of full scale (max_relative_displacement, "
                                 "max_geophone_velocity) at which a reading counts as clipped; got %g",
                                 c.clip_fraction);
    if (!fit_size(clip_d_, n, 1) || !fit_size(clip_g_, n, 1) || !fit_size(slew_d_, n, 1) || !fit_size(slew_g_, n, 1))
      return ConfigStatus::error(ConfigCode::SizeMismatch, "target_frequency_hz", "DOF count does not fit");
    clip_d_ = full_scale_d * static_cast<Scalar>(c.clip_fraction);
    clip_g_ = full_scale_g * static_cast<Scalar>(c.clip_fraction);

    const struct {
      const char* name;
      const Vector<double, NDof>* v;
      const char* unit;
      DofVec* out;
    } slews[2] = {{"max_displacement_slew", &c.max_displacement_slew, "m/s", &slew_d_},
                  {"max_geophone_slew", &c.max_geophone_slew, "m/s^2", &slew_g_}};
    bool spike = false;
    for (const auto& f : slews) {
      f.out->setZero();
      if (f.v->size() == 0) continue;
      if (f.v->size() != n)
        return ConfigStatus::error(ConfigCode::SizeMismatch, f.name,
                                   "needs one slew limit per DOF (%d) or none (off); got %d", static_cast<int>(n),
                                   static_cast<int>(f.v->size()));
      for (Eigen::Index i = 0; i < n; ++i) {
        const double v = (*f.v)(i);
        if (!finite(v) || v < 0.0)
          return ConfigStatus::error(finite(v) ? ConfigCode::InvalidRange : ConfigCode::NotFinite, f.name,
                                     "DOF %d: the slew limit must be a finite number >= 0 (%s; 0: off), got %g; "
                                     "size it at ~10x the fastest genuine rate of the reading",
                                     static_cast<int>(i), f.unit, v);
        if (v == 0.0) continue;
        ConfigStatus s = check_in_precision<Scalar>(f.name, v / c.sample_rate_hz, "the slew limit per sample", true);
        if (!s) return s;
        (*f.out)(i) = static_cast<Scalar>(v / c.sample_rate_hz);
        spike = true;
      }
    }
    if (c.disconnect_samples > 0) {
      const struct {
        const char* name;
        double v;
        const char* what;
      } ranges[2] = {{"disconnect_geophone_range", c.disconnect_geophone_range, "the geophone's flat range (m/s)"},
                     {"disconnect_gap_range", c.disconnect_gap_range, "the gap's moving range (m)"}};
      for (const auto& r : ranges) {
        if (!(r.v > 0.0) || !finite(r.v))
          return ConfigStatus::error(finite(r.v) ? ConfigCode::NotPositive : ConfigCode::NotFinite, r.name,
                                     "with disconnect_samples > 0, %s must be a finite number > 0, got %g", r.what,
                                     r.v);
        ConfigStatus s = check_in_precision<Scalar>(r.name, r.v, r.what, true);
        if (!s) return s;
      }
    }
    disconnect_g_ = static_cast<Scalar>(c.disconnect_geophone_range);
    disconnect_d_ = static_cast<Scalar>(c.disconnect_gap_range);
    clip_samples_ = c.clip_samples;
    frozen_samples_ = c.frozen_samples;
    disconnect_samples_ = c.disconnect_samples;
    spike_ = spike;
    enabled_ = clip_samples_ > 0 || frozen_samples_ > 0 || spike_ || disconnect_samples_ > 0;

    Counts* counts_of[6] = {&clip_run_d_, &clip_run_g_, &frozen_run_d_, &frozen_run_g_, &since_d_, &since_g_};
    for (Counts* k : counts_of)
      if (!fit_size(*k, n, 1))
        return ConfigStatus::error(ConfigCode::SizeMismatch, "target_frequency_hz", "DOF count does not fit");
    DofVec* values[8] = {&previous_d_, &previous_g_, &accepted_d_, &accepted_g_, &min_d_, &max_d_, &min_g_, &max_g_};
    for (DofVec* v : values)
      if (!fit_size(*v, n, 1))
        return ConfigStatus::error(ConfigCode::SizeMismatch, "target_frequency_hz", "DOF count does not fit");
    reset();
    return ConfigStatus::success();
  }

  bool enabled() const { return enabled_; }

  // Every detector to its start: the next sample is the first one seen.
  void reset() noexcept {
    clip_run_d_.setZero();
    clip_run_g_.setZero();
    frozen_run_d_.setZero();
    frozen_run_g_.setZero();
    since_d_.setOnes();
    since_g_.setOnes();
    previous_d_.setZero();
    previous_g_.setZero();
    accepted_d_.setZero();
    accepted_g_.setZero();
    window_ = 0;
    disconnected_ = false;
    primed_ = false;
  }

  // A sample the law refused before the detectors saw it (NaN, out of range): the spike test's
  // allowance grows with the time since its last accepted sample, as if this one had been seen.
  void skip() noexcept {
    if (!enabled_) return;
    for (Eigen::Index i = 0; i < since_d_.size(); ++i) {
      since_d_(i) = grow(since_d_(i));
      since_g_(i) = grow(since_g_(i));
    }
  }

  // The readings of one sample (in range and finite): Ok, or the fault they show. Each detector
  // updates its state on every sample, faulted or not, so that it sees the recovery.
  StepStatus check(const DofVec& d, const DofVec& g) noexcept {
    if (!enabled_) return StepStatus::Ok;
    bool spike = false, clipped = false, frozen = false;
    const Eigen::Index n = d.size();
    if (!primed_) {  // the first sample: nothing to compare with
      previous_d_ = d;
      previous_g_ = g;
      accepted_d_ = d;
      accepted_g_ = g;
      min_d_ = max_d_ = d;
      min_g_ = max_g_ = g;
      window_ = 1;
      primed_ = true;
    } else {
      for (Eigen::Index i = 0; i < n; ++i) {
        spike |= slew_fault(d(i), slew_d_(i), accepted_d_(i), since_d_(i));
        spike |= slew_fault(g(i), slew_g_(i), accepted_g_(i), since_g_(i));
        frozen |= run(d(i) == previous_d_(i), frozen_run_d_(i), frozen_samples_ - 1);
        frozen |= run(g(i) == previous_g_(i), frozen_run_g_(i), frozen_samples_ - 1);
      }
      previous_d_ = d;
      previous_g_ = g;
      if (disconnect_samples_ > 0) window(d, g);
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      clipped |= run(std::abs(d(i)) >= clip_d_(i), clip_run_d_(i), clip_samples_);
      clipped |= run(std::abs(g(i)) >= clip_g_(i), clip_run_g_(i), clip_samples_);
    }
    // The most immediate first: a spike is one sample, a clip or a freeze a run, a disconnection a
    // window.
    if (spike) return StepStatus::SpikeInput;
    if (clipped) return StepStatus::ClippedInput;
    if (frozen) return StepStatus::FrozenInput;
    if (disconnected_) return StepStatus::GeophoneDisconnected;
    return StepStatus::Ok;
  }

  // Every state, in a fixed order (snapshots: snapshot.hpp).
  template <class Visitor>
  void visit_state(Visitor&& v) {
    v(clip_run_d_);
    v(clip_run_g_);
    v(frozen_run_d_);
    v(frozen_run_g_);
    v(since_d_);
    v(since_g_);
    v(previous_d_);
    v(previous_g_);
    v(accepted_d_);
    v(accepted_g_);
    v(min_d_);
    v(max_d_);
    v(min_g_);
    v(max_g_);
    v(window_);
    v(disconnected_);
    v(primed_);
  }

 private:
  static constexpr std::int32_t max_count = 1 << 30;  // counts saturate: no overflow in a day-long fault
  static std::int32_t grow(std::int32_t k) noexcept { return k < max_count ? k + 1 : k; }

  // Counts a condition's run; true once it has lasted `limit` samples (limit <= 0: off).
  static bool run(bool condition, std::int32_t& count, int limit) noexcept {
    count = condition ? grow(count) : 0;
    return limit > 0 && count >= limit;
  }

  // The slew test of one reading; on a pass the reading becomes the reference.
  static bool slew_fault(Scalar x, Scalar per_sample, Scalar& accepted, std::int32_t& since) noexcept {
    if (per_sample == Scalar(0)) return false;
    if (std::abs(x - accepted) > per_sample * static_cast<Scalar>(since)) {
      since = grow(since);
      return true;
    }
    accepted = x;
    since = 1;
    return false;
  }

  // The disconnection window: ranges of both readings; decided at the window's end.
  void window(const DofVec& d, const DofVec& g) noexcept {
    min_d_ = min_d_.cwiseMin(d);
    max_d_ = max_d_.cwiseMax(d);
    min_g_ = min_g_.cwiseMin(g);
    max_g_ = max_g_.cwiseMax(g);
    if (++window_ < disconnect_samples_) return;
    bool flat_while_moving = false;
    for (Eigen::Index i = 0; i < d.size(); ++i)
      flat_while_moving |= (max_g_(i) - min_g_(i) < disconnect_g_) & (max_d_(i) - min_d_(i) > disconnect_d_);
    disconnected_ = flat_while_moving;
    min_d_ = max_d_ = d;
    min_g_ = max_g_ = g;
    window_ = 1;
  }

  // Configuration.
  DofVec clip_d_, clip_g_;  // |x| at or above: at full scale
  DofVec slew_d_, slew_g_;  // slew limit per sample (0: off)
  Scalar disconnect_g_ = Scalar(0), disconnect_d_ = Scalar(0);
  int clip_samples_ = 0, frozen_samples_ = 0, disconnect_samples_ = 0;
  bool spike_ = false, enabled_ = false;

  // State.
  Counts clip_run_d_, clip_run_g_, frozen_run_d_, frozen_run_g_;  // runs so far
  Counts since_d_, since_g_;                                      // samples since the last accepted one
  DofVec previous_d_, previous_g_;                                // the previous reading (frozen)
  DofVec accepted_d_, accepted_g_;                                // the last accepted reading (spike)
  DofVec min_d_, max_d_, min_g_, max_g_;                          // this window's ranges
  std::int32_t window_ = 0;                                       // samples in the window
  bool disconnected_ = false;
  bool primed_ = false;
};

}  // namespace skyreach
