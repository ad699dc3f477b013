// Fault injection (issue 10): a table of faults that the rig (rig.hpp) applies to what its
// controller reads and to what its actuators receive, to exercise the controller's fault
// detection (sensor_faults.hpp) and its safe output.
//
// Each entry: a kind, a channel (the gap sensor or the geophone of DOF `index`, or actuator
// `index`), a start and a duration (s), and a value where the kind needs one. A fault is active on
// the control samples k with start <= t_k < start + duration (t_k = k / fs, the same rounding as
// engage_at). Where each kind acts:
//
//   sensor channels (gap, m; geophone, m/s): at the ADC's input, after the sensor, its noise and
//   the anti-aliasing filter; the ADC then quantises and clamps as usual, so a bias or gain that
//   takes the signal beyond full scale clips the reading at the ADC's rail:
//     dropout     the reading is 0 (code 0: a dead link or an open input that reads zero)
//     stuck       the reading holds the value it had on the fault's first sample
//     spike       value (m or m/s) added on one sample (the fault lasts exactly one sample)
//     bias        value (m or m/s) added on every sample of the fault
//     gain        the signal multiplied by value (a sensitivity error; 0: dead, < 0: reversed)
//     saturation  the reading at the ADC's rail: value +1 the upper end code, -1 the lower
//   actuator channel (V): on the command the delay line delivers, at the DAC:
//     dropout     the DAC outputs 0 V        stuck  it holds its output of the first sample
//     spike/bias  value (V) added to the command before the DAC (which clamps at its range)
//     gain        the command multiplied by value before the DAC
//     saturation  the DAC at its rail (+1 upper, -1 lower): an actuator saturation burst
//
// Faults on one channel must not overlap (refused at configuration); faults on different channels
// may. The controller is never told: it sees only the readings.
//
// Per sample the injector costs a few comparisons per channel (one branch when the table is empty)
// and never allocates: configure() sorts the table per channel, at() walks a cursor forward.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "../sample_count.hpp"
#include "../status.hpp"
#include "converter.hpp"

namespace skyreach::sim {

enum class FaultKind : std::uint8_t { Dropout = 0, Stuck, Spike, Bias, Gain, Saturation };
enum class FaultChannel : std::uint8_t { Gap = 0, Geophone, Actuator };

inline const char* to_string(FaultKind k) {
  switch (k) {
    case FaultKind::Dropout: return "dropout";
    case FaultKind::Stuck: return "stuck";
    case FaultKind::Spike: return "spike";
    case FaultKind::Bias: return "bias";
    case FaultKind::Gain: return "gain";
    case FaultKind::Saturation: return "saturation";
  }
  return "unknown";
}
inline const char* to_string(FaultChannel c) {
  switch (c) {
    case FaultChannel::Gap: return "gap";
    case FaultChannel::Geophone: return "geophone";
    case FaultChannel::Actuator: return "actuator";
  }
  return "unknown";
}
inline bool parse_fault_kind(const char* s, FaultKind& out) {
  for (int k = 0; k <= static_cast<int>(FaultKind::Saturation); ++k)
    if (s != nullptr && std::strcmp(s, to_string(static_cast<FaultKind>(k))) == 0)
      return out = static_cast<FaultKind>(k), true;
  return false;
}
inline bool parse_fault_channel(const char* s, FaultChannel& out) {
  for (int c = 0; c <= static_cast<int>(FaultChannel::Actuator); ++c)
    if (s != nullptr && std::strcmp(s, to_string(static_cast<FaultChannel>(c))) == 0)
      return out = static_cast<FaultChannel>(c), true;
  return false;
}

struct FaultConfig {
  FaultKind kind = FaultKind::Dropout;
  FaultChannel channel = FaultChannel::Gap;
  int index = 0;          // the DOF (gap, geophone) or the actuator
  double start = 0.0;     // s
  double duration = 0.0;  // s; a spike's covers exactly one sample
  // bias, spike: the offset in the channel's unit (m, m/s, V); gain: the factor; saturation: +1
  // (upper rail) or -1 (lower rail); dropout, stuck: none (0).
  double value = 0.0;
};

// The table's size limit: the `fault` record channel (record.hpp) holds 1 + an entry's index in
// one byte.
inline constexpr int max_faults = 255;

// Samples first <= k < end of a fault.
struct FaultSpan {
  Eigen::Index first = 0, end = 0;
};

namespace detail {

inline double fault_sample(double t, double fs) { return first_sample_at_or_after(t, fs, 1e-6); }

inline const char* fault_channel_text(FaultChannel c) {
  return c == FaultChannel::Gap        ? "the gap sensor of DOF"
         : c == FaultChannel::Geophone ? "the geophone of DOF"
                                       : "actuator";
}

}  // namespace detail

// The samples fault f is active on at fs (valid only for an entry validate_faults() accepts).
inline FaultSpan fault_span(const FaultConfig& f, double fs) {
  FaultSpan s;
  to_index(detail::fault_sample(f.start, fs), 1e15, s.first);
  to_index(detail::fault_sample(f.start + f.duration, fs), 1e15, s.end);
  if (f.kind == FaultKind::Spike) s.end = s.first + 1;
  return s;
}

// Every entry for a plant of n DOF and r actuators at the control rate fs; `samples` is the run's
// length in control samples (NaN when not known yet: a recorded base motion sets it). Errors name
// the entry and its field as the scenario does: "faults[2].duration".
inline ConfigStatus validate_faults(const std::vector<FaultConfig>& faults, Eigen::Index n, Eigen::Index r, double fs,
                                    double samples) {
  if (faults.size() > static_cast<std::size_t>(max_faults))
    return ConfigStatus::error(ConfigCode::InvalidRange, "faults", "at most %d faults per run, got %d", max_faults,
                               static_cast<int>(faults.size()));
  char field[48];
  auto name = [&](std::size_t i, const char* what) {
    std::snprintf(field, sizeof field, "faults[%d].%s", static_cast<int>(i), what);
    return field;
  };
  for (std::size_t i = 0; i < faults.size(); ++i) {
    const FaultConfig& f = faults[i];
    if (static_cast<int>(f.kind) > static_cast<int>(FaultKind::Saturation))
      return ConfigStatus::error(ConfigCode::InvalidOption, name(i, "kind"),
                                 "must be dropout, stuck, spike, bias, gain or saturation");
    if (static_cast<int>(f.channel) > static_cast<int>(FaultChannel::Actuator))
      return ConfigStatus::error(ConfigCode::InvalidOption, name(i, "channel"), "must be gap, geophone or actuator");
    const bool actuator = f.channel == FaultChannel::Actuator;
    const Eigen::Index count = actuator ? r : n;
    if (f.index < 0 || f.index >= count)
      return ConfigStatus::error(ConfigCode::InvalidRange, name(i, "index"),
                                 "%s %d does not exist: the %s channels are %s 0..%d", actuator ? "actuator" : "DOF",
                                 f.index, to_string(f.channel), actuator ? "actuators" : "DOF",
                                 static_cast<int>(count) - 1);
    if (!std::isfinite(f.start) || f.start < 0.0)
      return ConfigStatus::error(std::isfinite(f.start) ? ConfigCode::InvalidRange : ConfigCode::NotFinite,
                                 name(i, "start"), "must be a time >= 0 (s) within the run, got %g", f.start);
    if (!std::isfinite(f.duration) || !(f.duration > 0.0))
      return ConfigStatus::error(std::isfinite(f.duration) ? ConfigCode::NotPositive : ConfigCode::NotFinite,
                                 name(i, "duration"), "must be a time > 0 (s), got %g", f.duration);
    const double first = detail::fault_sample(f.start, fs), end = detail::fault_sample(f.start + f.duration, fs);
    if (!(first <= 1e15) || !(end <= 1e15))
      return ConfigStatus::error(ConfigCode::InvalidRange, name(i, "start"),
                                 "%g s + %g s at %g Hz is beyond any run; check the units (s)", f.start, f.duration,
                                 fs);
    if (f.kind == FaultKind::Spike) {
      if (end - first != 1.0)
        return ConfigStatus::error(ConfigCode::InvalidRange, name(i, "duration"),
                                   "a spike lasts one control sample (1/fs = %g s), but %g s from %g s covers %.0f; "
                                   "use duration = %g, or a bias for a longer offset",
                                   1.0 / fs, f.duration, f.start, end - first, 1.0 / fs);
    } else if (!(end > first)) {
      return ConfigStatus::error(ConfigCode::InvalidRange, name(i, "duration"),
                                 "%g s from %g s covers no control sample (t_k = k / %g Hz); make it at least 1/fs = "
                                 "%g s",
                                 f.duration, f.start, fs, 1.0 / fs);
    }
    if (samples == samples && !(first < samples))
      return ConfigStatus::error(ConfigCode::InvalidRange, name(i, "start"),
                                 "%g s is at or after the end of the run (%g s); start the fault within it", f.start,
                                 samples / fs);
    const char* unit = f.channel == FaultChannel::Gap ? "m" : f.channel == FaultChannel::Geophone ? "m/s" : "V";
    switch (f.kind) {
      case FaultKind::Dropout:
      case FaultKind::Stuck:
        if (f.value != 0.0)
          return ConfigStatus::error(ConfigCode::InvalidOption, name(i, "value"),
                                     "a %s fault takes no value (it %s); leave it out (0)", to_string(f.kind),
                                     f.kind == FaultKind::Dropout ? "reads 0" : "holds the reading");
        break;
      case FaultKind::Spike:
      case FaultKind::Bias:
        if (!std::isfinite(f.value) || f.value == 0.0)
          return ConfigStatus::error(
              std::isfinite(f.value) ? ConfigCode::InvalidRange : ConfigCode::NotFinite, name(i, "value"),
              "a %s needs its offset, a finite number != 0 in %s (the %s channel's unit), got %g", to_string(f.kind),
              unit, to_string(f.channel), f.value);
        break;
      case FaultKind::Gain:
        if (!std::isfinite(f.value))
          return ConfigStatus::error(ConfigCode::NotFinite, name(i, "value"),
                                     "a gain fault needs its factor, a finite number (0: dead, -1: reversed), got %g",
                                     f.value);
        break;
      case FaultKind::Saturation:
        if (f.value != 1.0 && f.value != -1.0)
          return ConfigStatus::error(ConfigCode::InvalidRange, name(i, "value"),
                                     "a saturation needs its rail: +1 (the upper end) or -1 (the lower), got %g",
                                     f.value);
        break;
    }
  }
  // Faults on one channel may not overlap: which one would act is not defined.
  for (std::size_t j = 1; j < faults.size(); ++j)
    for (std::size_t i = 0; i < j; ++i) {
      const FaultConfig &a = faults[i], &b = faults[j];
      if (a.channel != b.channel || a.index != b.index) continue;
      const FaultSpan sa = fault_span(a, fs), sb = fault_span(b, fs);
      if (sa.first < sb.end && sb.first < sa.end)
        return ConfigStatus::error(ConfigCode::InvalidRange, name(j, "start"),
                                   "overlaps faults[%d] on %s %d (samples %lld..%lld and %lld..%lld); faults on one "
                                   "channel must not overlap: start this one after the other ends",
                                   static_cast<int>(i), detail::fault_channel_text(a.channel), a.index,
                                   static_cast<long long>(sa.first), static_cast<long long>(sa.end - 1),
                                   static_cast<long long>(sb.first), static_cast<long long>(sb.end - 1));
    }
  return ConfigStatus::success();
}

// The table compiled per channel: what the rig asks each sample.
class FaultInjector {
 public:
  // Checks the table (validate_faults without the run's length) and sorts it per channel.
  ConfigStatus configure(const std::vector<FaultConfig>& faults, Eigen::Index n, Eigen::Index r, double fs) {
    ConfigStatus s = validate_faults(faults, n, r, fs, std::numeric_limits<double>::quiet_NaN());
    if (!s) return s;
    n_ = n;
    entries_.clear();
    for (const FaultConfig& f : faults) entries_.push_back({f.kind, f.value, fault_span(f, fs)});
    slots_.assign(static_cast<std::size_t>(2 * n + r), Slot{});
    order_.clear();
    for (std::size_t c = 0; c < slots_.size(); ++c) {
      Slot& slot = slots_[c];
      slot.begin = static_cast<int>(order_.size());
      for (std::size_t i = 0; i < faults.size(); ++i)
        if (slot_of(faults[i].channel, faults[i].index) == c) order_.push_back(static_cast<int>(i));
      slot.end = static_cast<int>(order_.size());
      std::sort(order_.begin() + slot.begin, order_.begin() + slot.end, [&](int a, int b) {
        return entries_[static_cast<std::size_t>(a)].span.first < entries_[static_cast<std::size_t>(b)].span.first;
      });
    }
    enabled_ = !entries_.empty();
    restart();
    return ConfigStatus::success();
  }

  bool enabled() const { return enabled_; }

  // Back to before sample 0.
  void restart() noexcept {
    for (Slot& s : slots_) {
      s.cursor = s.begin;
      s.active = -1;
      s.first = false;
      s.held = 0.0;
    }
    active_code_ = 0;
  }

  // The faults active at sample k (k never decreasing between restarts).
  void at(Eigen::Index k) noexcept {
    if (!enabled_) return;
    int code = 0;
    for (Slot& s : slots_) {
      while (s.cursor < s.end && entry(order_[static_cast<std::size_t>(s.cursor)]).span.end <= k) ++s.cursor;
      s.active = -1;
      s.first = false;
      if (s.cursor < s.end) {
        const int i = order_[static_cast<std::size_t>(s.cursor)];
        const FaultSpan& span = entry(i).span;
        if (span.first <= k) {
          s.active = i;
          s.first = k == span.first;
          if (code == 0 || i + 1 < code) code = i + 1;
        }
      }
    }
    active_code_ = code;
  }

  // The reading (SI) of a sensor channel whose ADC input is gain x analog volts.
  double reading(FaultChannel c, Eigen::Index i, double analog, const Converter& adc, double gain) noexcept {
    if (!enabled_) return adc(gain * analog) / gain;
    Slot& s = slots_[slot_of(c, i)];
    if (s.active < 0) return adc(gain * analog) / gain;
    const Entry& e = entry(s.active);
    switch (e.kind) {
      case FaultKind::Dropout: return 0.0;
      case FaultKind::Stuck:
        if (s.first) s.held = adc(gain * analog) / gain;
        return s.held;
      case FaultKind::Spike:
      case FaultKind::Bias: return adc(gain * (analog + e.value)) / gain;
      case FaultKind::Gain: return adc(gain * (analog * e.value)) / gain;
      case FaultKind::Saturation: return adc(e.value > 0.0 ? rail : -rail) / gain;
    }
    return adc(gain * analog) / gain;
  }

  // The DAC output (V) for actuator j's command.
  double drive(Eigen::Index j, double command, const Converter& dac) noexcept {
    if (!enabled_) return dac(command);
    Slot& s = slots_[slot_of(FaultChannel::Actuator, j)];
    if (s.active < 0) return dac(command);
    const Entry& e = entry(s.active);
    switch (e.kind) {
      case FaultKind::Dropout: return 0.0;
      case FaultKind::Stuck:
        if (s.first) s.held = dac(command);
        return s.held;
      case FaultKind::Spike:
      case FaultKind::Bias: return dac(command + e.value);
      case FaultKind::Gain: return dac(command * e.value);
      case FaultKind::Saturation: return dac(e.value > 0.0 ? rail : -rail);
    }
    return dac(command);
  }

  // 1 + the table index of the fault active at the last at() (the lowest if several), 0: none.
  int active() const { return active_code_; }

 private:
  static constexpr double rail = 1e300;  // beyond any converter's range: its end code

  struct Entry {
    FaultKind kind;
    double value;
    FaultSpan span;
  };
  struct Slot {
    int begin = 0, end = 0, cursor = 0;  // this channel's entries: order_[begin, end), sorted by start
    int active = -1;                     // the table index active now, -1 none
    bool first = false;                  // this is the active fault's first sample
    double held = 0.0;                   // stuck: the value held
  };

  std::size_t slot_of(FaultChannel c, Eigen::Index i) const {
    const Eigen::Index base = c == FaultChannel::Gap ? 0 : c == FaultChannel::Geophone ? n_ : 2 * n_;
    return static_cast<std::size_t>(base + i);
  }
  const Entry& entry(int i) const { return entries_[static_cast<std::size_t>(i)]; }

  std::vector<Entry> entries_;  // in table order
  std::vector<int> order_;      // table indices grouped by channel slot
  std::vector<Slot> slots_;     // gap 0..n-1, geophone n..2n-1, actuator 2n..2n+r-1
  Eigen::Index n_ = 0;
  int active_code_ = 0;
  bool enabled_ = false;
};

}  // namespace skyreach::sim
