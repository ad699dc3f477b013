// The sensing and actuation chain of the paper's rig (section III): a geophone on the platform
// (eq. 15) and a gap sensor for x - x0, each with a gain to volts, additive white noise, a 3 kHz
// analog anti-aliasing filter and a 16-bit ADC; a 14-bit DAC drives the actuator; the command
// computed from the samples at t_k is applied `delay_samples` samples later (computation delay).
//
// The noise densities are one-sided, referred to the sensor's input (m/s/sqrt(Hz) for the geophone,
// m/sqrt(Hz) for the gap sensor), white and added before the anti-aliasing filter. In the simulation
// they are drawn once per integration step h and held, with variance density^2 / (2 h), which has
// that one-sided density up to far above the anti-aliasing corner.
//
// A base-motion sensor is simulated too, for the model-reference baseline (model_reference.hpp),
// which needs the base velocity; the model-reaching controller never reads it. 'ideal' is the true
// base velocity through the same anti-aliasing filter as the other channels, noiseless and not
// quantised. 'band_limited' is a velocity sensor that is valid only below its bandwidth, like the
// wheel-hub sensor of the paper's introduction: white noise, a second-order low-pass at
// base_sensor_bandwidth_hz, the anti-aliasing filter, a gain to volts and the ADC (simulated by rig.hpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

#include "../filters.hpp"
#include "../status.hpp"
#include "../validation.hpp"
#include "analog_filter.hpp"
#include "converter.hpp"

namespace skyreach::sim {

enum class BaseSensorKind : std::uint8_t { Ideal = 0, BandLimited = 1 };

inline const char* to_string(BaseSensorKind k) { return k == BaseSensorKind::Ideal ? "ideal" : "band_limited"; }

inline bool parse_base_sensor_kind(const char* s, BaseSensorKind& out) {
  if (std::strcmp(s, "ideal") == 0) {
    out = BaseSensorKind::Ideal;
  } else if (std::strcmp(s, "band_limited") == 0) {
    out = BaseSensorKind::BandLimited;
  } else {
    return false;
  }
  return true;
}

// The one list of SensorConfig's fields, X(name): the scenario keys sensors.<name> and the bound
// properties (checked by tests/python/test_fmu_rig.py; the rig FMU's parameters).
#define SKYREACH_SENSOR_CONFIG_FIELDS(X) \
  X(geophone_frequency_hz)               \
  X(geophone_damping)                    \
  X(geophone_gain)                       \
  X(gap_gain)                            \
  X(geophone_noise_density)              \
  X(gap_noise_density)                   \
  X(anti_aliasing)                       \
  X(anti_aliasing_hz)                    \
  X(anti_aliasing_damping)               \
  X(quantise)                            \
  X(adc_bits)                            \
  X(adc_range)                           \
  X(dac_bits)                            \
  X(dac_range)                           \
  X(delay_samples)                       \
  X(base_sensor)                         \
  X(base_sensor_bandwidth_hz)            \
  X(base_sensor_damping)                 \
  X(base_sensor_gain)                    \
  X(base_sensor_noise_density)

struct SensorConfig {
  // The real geophone (eq. 15); the controller's geophone_frequency_hz/damping is its belief.
  double geophone_frequency_hz = 5.0;
  double geophone_damping = 0.7;
  double geophone_gain = 1e4;  // V per (m/s), sensor and preamplifier, before the ADC
  double gap_gain = 2e4;       // V per m

  double geophone_noise_density = 0.0;  // (m/s)/sqrt(Hz)
  double gap_noise_density = 0.0;       // m/sqrt(Hz)

  bool anti_aliasing = true;  // second-order low-pass on both channels, simulated at the fine rate
  double anti_aliasing_hz = 3000.0;
  double anti_aliasing_damping = 0.7071;  // Butterworth

  bool quantise = true;  // false: ideal converters (still clamped at their range)
  int adc_bits = 16;
  double adc_range = 10.0;  // +/- V
  int dac_bits = 14;
  double dac_range = 10.0;  // +/- V; with B normalised, u in volts is the force in newtons

  int delay_samples = 1;  // u computed from the samples at t_k is applied from t_{k + delay}

  // Base velocity sensor (read only by the model-reference controller).
  BaseSensorKind base_sensor = BaseSensorKind::Ideal;
  double base_sensor_bandwidth_hz = 10.0;  // band_limited: low-pass corner
  double base_sensor_damping = 0.7071;     // band_limited: low-pass damping (Butterworth)
  double base_sensor_gain = 1e4;           // band_limited: V per (m/s), before the ADC
  double base_sensor_noise_density = 0.0;  // band_limited: (m/s)/sqrt(Hz), white, before the low-pass

  static constexpr int max_delay_samples = 100000;

  AnalogGeophone geophone() const {
    return AnalogGeophone{AnalogLowpass2{2.0 * pi * geophone_frequency_hz, geophone_damping}};
  }
  AnalogLowpass2 anti_aliasing_filter() const { return {2.0 * pi * anti_aliasing_hz, anti_aliasing_damping}; }
  AnalogLowpass2 base_sensor_filter() const { return {2.0 * pi * base_sensor_bandwidth_hz, base_sensor_damping}; }
  Converter adc() const { return Converter(adc_bits, adc_range, quantise); }
  Converter dac() const { return Converter(dac_bits, dac_range, quantise); }

  // Every field, named "sensors.<field>".
  ConfigStatus validate() const {
    struct Positive {
      const char* field;
      double value;
      const char* what;
    };
    const Positive positive[] = {
        {"sensors.geophone_frequency_hz", geophone_frequency_hz, "the geophone resonance (Hz)"},
        {"sensors.geophone_damping", geophone_damping, "the geophone damping ratio"},
        {"sensors.geophone_gain", geophone_gain, "the geophone gain (V per m/s)"},
        {"sensors.gap_gain", gap_gain, "the gap-sensor gain (V per m)"},
        {"sensors.anti_aliasing_hz", anti_aliasing_hz, "the anti-aliasing corner (Hz)"},
        {"sensors.anti_aliasing_damping", anti_aliasing_damping, "the anti-aliasing damping ratio"},
        {"sensors.adc_range", adc_range, "the ADC range (+/- V)"},
        {"sensors.dac_range", dac_range, "the DAC range (+/- V)"},
        {"sensors.base_sensor_bandwidth_hz", base_sensor_bandwidth_hz, "the base sensor's bandwidth (Hz)"},
        {"sensors.base_sensor_damping", base_sensor_damping, "the base sensor's low-pass damping ratio"},
        {"sensors.base_sensor_gain", base_sensor_gain, "the base sensor gain (V per m/s)"},
    };
    for (const Positive& p : positive) {
      ConfigStatus s = check_positive(p.field, p.value, p.what);
      if (!s) return s;
    }
    const Positive densities[] = {
        {"sensors.geophone_noise_density", geophone_noise_density, "the geophone noise density ((m/s)/sqrt(Hz))"},
        {"sensors.gap_noise_density", gap_noise_density, "the gap-sensor noise density (m/sqrt(Hz))"},
        {"sensors.base_sensor_noise_density", base_sensor_noise_density,
         "the base sensor noise density ((m/s)/sqrt(Hz))"},
    };
    for (const Positive& p : densities) {
      if (!std::isfinite(p.value) || p.value < 0.0)
        return ConfigStatus::error(std::isfinite(p.value) ? ConfigCode::InvalidRange : ConfigCode::NotFinite, p.field,
                                   "%s must be finite and >= 0 (0 for a noiseless sensor), got %g", p.what, p.value);
    }
    if (adc_bits < 2 || adc_bits > 32)
      return ConfigStatus::error(ConfigCode::InvalidRange, "sensors.adc_bits",
                                 "the ADC resolution must be 2..32 bits (the paper's ADCs have 16), got %d", adc_bits);
    if (dac_bits < 2 || dac_bits > 32)
      return ConfigStatus::error(ConfigCode::InvalidRange, "sensors.dac_bits",
                                 "the DAC resolution must be 2..32 bits (the paper's DAC has 14), got %d", dac_bits);
    if (delay_samples < 0 || delay_samples > max_delay_samples)
      return ConfigStatus::error(ConfigCode::InvalidRange, "sensors.delay_samples",
                                 "the computation delay must be 0..%d control samples (the paper's loop: 1), got %d",
                                 max_delay_samples, delay_samples);
    if (base_sensor != BaseSensorKind::Ideal && base_sensor != BaseSensorKind::BandLimited)
      return ConfigStatus::error(ConfigCode::InvalidOption, "sensors.base_sensor", "must be 'ideal' or 'band_limited'");
    return ConfigStatus::success();
  }
};

}  // namespace skyreach::sim
