// Status values returned instead of exceptions, so the core builds with -fno-exceptions and the
// real-time path never throws.
#pragma once

#include <cstdarg>
#include <cstddef>
#include <cstdint>
#include <cstdio>

namespace skyreach {

// Why a configuration was refused. Checked when a controller (or filter, or plant) is configured,
// never in step().
enum class ConfigCode : std::uint8_t {
  Ok = 0,
  NotFinite,                     // NaN or Inf where a number is required
  NotPositive,                   // frequency, damping, rate, gain or time constant <= 0
  SizeMismatch,                  // a vector or matrix has the wrong shape for the configured sizes
  NotSymmetricPositiveDefinite,  // P, k_d, M, ... must be SPD
  NotFullRowRank,                // B must have full row rank (eq. 10 needs its right pseudo-inverse)
  SampleRateTooLow,              // a filter's corner is too close to the Nyquist frequency
  GeophoneUnstable,              // eq. (17) violated by the geophone/target pair
  InvalidRange,                  // e.g. output_min >= output_max
  InvalidOption,                 // an enumerated option out of range
};

inline const char* to_string(ConfigCode c) {
  switch (c) {
    case ConfigCode::Ok: return "ok";
    case ConfigCode::NotFinite: return "not finite";
    case ConfigCode::NotPositive: return "not positive";
    case ConfigCode::SizeMismatch: return "size mismatch";
    case ConfigCode::NotSymmetricPositiveDefinite: return "not symmetric positive definite";
    case ConfigCode::NotFullRowRank: return "not full row rank";
    case ConfigCode::SampleRateTooLow: return "sample rate too low";
    case ConfigCode::GeophoneUnstable: return "geophone/target violates eq. (17)";
    case ConfigCode::InvalidRange: return "invalid range";
    case ConfigCode::InvalidOption: return "invalid option";
  }
  return "unknown";
}

// Result of a configuration (ConfigStatus) or of a snapshot or restore (SnapshotStatus,
// snapshot.hpp): a code, the dotted name of the offending field (as the Python and scenario layers
// spell it), and a message that says what is wrong and how to fix it. Fixed-size buffers: no
// allocation, usable on bare-metal targets and on the real-time path.
template <typename Code, std::size_t MessageSize>
struct BasicStatus {
  Code code = Code::Ok;
  char field[64] = {0};
  char message[MessageSize] = {0};

  bool ok() const { return code == Code::Ok; }
  explicit operator bool() const { return ok(); }

  static BasicStatus success() { return BasicStatus{}; }

  // printf-style message; the field name is copied as given.
#if defined(__GNUC__)
  __attribute__((format(printf, 3, 4)))
#endif
  static BasicStatus error(Code code, const char* field, const char* fmt, ...) noexcept {
    BasicStatus s;
    s.code = code;
    std::snprintf(s.field, sizeof s.field, "%s", field);
    std::va_list args;
    va_start(args, fmt);
    std::vsnprintf(s.message, sizeof s.message, fmt, args);
    va_end(args);
    return s;
  }
};

using ConfigStatus = BasicStatus<ConfigCode, 384>;

// The one way a field gains the name of what holds it, from C++ to the Python messages: "kd" ->
// "law.kd" (the model-reference config's nesting) -> "controller.kd" (the scenario's section).
// `strip`, if given and leading the field, is removed first ("law." where the nesting is not the
// scenario's). Fixed buffers, as the status itself; a field that does not fit is truncated.
template <typename Code, std::size_t MessageSize>
BasicStatus<Code, MessageSize> with_field_prefix(const BasicStatus<Code, MessageSize>& s, const char* prefix,
                                                 const char* strip = nullptr) noexcept {
  if (s.ok()) return s;
  const char* rest = s.field;
  if (strip != nullptr) {
    std::size_t i = 0;
    while (strip[i] != '\0' && rest[i] == strip[i]) ++i;
    if (strip[i] == '\0') rest += i;
  }
  BasicStatus<Code, MessageSize> out = s;
  std::snprintf(out.field, sizeof out.field, "%s%s", prefix, rest);
  return out;
}

// What one step() did. Exactly one value per sample; the output is always finite. The values are
// stable (records store them as numbers): new ones are appended.
enum class StepStatus : std::uint8_t {
  Ok = 0,         // engaged, output within the actuator range
  Saturated,      // engaged, output clamped to [output_min, output_max] on at least one channel
  Disengaged,     // filters run, output is zero, estimates held
  InputFault,     // a measurement was NaN/Inf or outside its plausible range: safe output, states held
  NumericFault,   // the law produced a non-finite value: safe output, estimates held
  NotConfigured,  // configure() has not succeeded: safe output (zero)
  // Sensor faults (sensor_faults.hpp), each refused like an InputFault: safe output, states held.
  ClippedInput,          // a reading at its ADC's full scale for clip_samples samples in a row
  FrozenInput,           // a reading bit-identical for frozen_samples samples in a row
  SpikeInput,            // a reading that jumped by more than its slew limit in one sample
  GeophoneDisconnected,  // the geophone flat while the gap sensor moves (disconnect_samples window)
  // After a sensor fault, for recovery_samples good samples: the filters and the manifold (or
  // reference model) run on the readings while the output stays the safe output and a-hat is held;
  // then the law resumes, seated. Not a fault: the readings are good.
  Recovering,
};
inline constexpr int step_status_count = 11;

inline const char* to_string(StepStatus s) {
  switch (s) {
    case StepStatus::Ok: return "ok";
    case StepStatus::Saturated: return "saturated";
    case StepStatus::Disengaged: return "disengaged";
    case StepStatus::InputFault: return "input fault";
    case StepStatus::NumericFault: return "numeric fault";
    case StepStatus::NotConfigured: return "not configured";
    case StepStatus::ClippedInput: return "clipped input";
    case StepStatus::FrozenInput: return "frozen input";
    case StepStatus::SpikeInput: return "spike input";
    case StepStatus::GeophoneDisconnected: return "geophone disconnected";
    case StepStatus::Recovering: return "recovering";
  }
  return "unknown";
}

// One of the sensor faults that sensor_faults.hpp detects beyond NaN and range.
inline bool is_sensor_fault(StepStatus s) {
  return s == StepStatus::ClippedInput || s == StepStatus::FrozenInput || s == StepStatus::SpikeInput ||
         s == StepStatus::GeophoneDisconnected;
}

// A sample whose output is the safe output, not the law's.
inline bool is_fault(StepStatus s) {
  return s == StepStatus::InputFault || s == StepStatus::NumericFault || s == StepStatus::NotConfigured ||
         is_sensor_fault(s);
}

// What a controller has done since it was configured or reset: a plain struct (trivially copyable,
// fixed size) that a telemetry reader or a snapshot can copy as it is. Indexed by StepStatus.
struct StepCounters {
  std::uint64_t steps = 0;                         // step() calls: the index of the next sample
  std::uint64_t samples[step_status_count] = {};   // samples that returned each status
  std::uint64_t episodes[step_status_count] = {};  // runs of one or more samples of each status
  std::uint64_t trips = 0;                         // disengaged by disengage_after_faults

  std::uint64_t count(StepStatus s) const { return samples[static_cast<int>(s)]; }
  std::uint64_t episodes_of(StepStatus s) const { return episodes[static_cast<int>(s)]; }
};

}  // namespace skyreach
